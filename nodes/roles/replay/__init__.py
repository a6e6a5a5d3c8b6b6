"""Replay: republish a bag's topics under /clock, so any node (or a user's flight software) runs on them."""
