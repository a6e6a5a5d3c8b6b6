"""Recorder: writes every topic of a run to a rosbag2-compatible MCAP bag; also recovers a killed one."""
