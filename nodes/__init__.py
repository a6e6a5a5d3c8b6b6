"""navloop: the ROS 2 nodes of the emulator and the library they share.

- ``nodes.roles``: the ROS nodes, one folder per role (``python -m nodes.roles.<role>``), each a pure
  numpy/scipy model beside a thin adapter (``node.py``);
- the shared library: ``astro`` (astrodynamics), ``sim`` (flow control and the node base), ``bag``
  (rosbag2 MCAP bags), ``launch`` (the launcher and the batch runner), ``analysis``, ``ground`` (ground
  OD covariance analysis), ``doctor``, ``cli`` (the ``navloop`` command), ``scenario``, ``config``,
  ``errors``, ``rng``, ``rosenv``.

Importing any of it has no side effect: the safe ROS discovery defaults are set by the processes
themselves when they start rclpy (``nodes.rosenv.init_rclpy``). docs/ARCHITECTURE.md has the map.
"""
