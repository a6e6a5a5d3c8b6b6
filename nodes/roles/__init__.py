"""The ROS nodes, one folder per role: the pure model(s) of the role beside its thin ROS adapter
(``node.py``), started as ``python -m nodes.roles.<role>``.

Per spacecraft: ``truth_world``, ``navigator``, ``gnc_averager``, ``geons``; per run: ``sim_clock``
(the clock driver), ``recorder``, ``replay``.
"""
