"""The topic contract and the one place that maps navloop's domain records to common_interfaces messages.

- ``contract``: the table of topics (name, message type, producer and consumer roles, processing order,
  codec methods), from which the launcher, the nodes, the batch runner, the recorder and the analysis
  derive what they publish, subscribe to and read;
- ``records``: the domain records, one per topic;
- ``codec``: records <-> the messages' serialized CDR bytes (what nodes publish and bags hold);
- ``cdr``: the CDR layouts of the message types, compiled from their ROS 2 Jazzy definitions.

It imports nothing from ``nodes``: ``msgs_py/README.md`` documents ``codec`` and ``records`` as the
public API for a node of your own (``examples/point_solution_estimator.py``).
"""
