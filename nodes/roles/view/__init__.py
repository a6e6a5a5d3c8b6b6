"""The live view: the 3D scene and plot series (``model.py``) and the Foxglove WebSocket side channel
(``server.py``). Not a node of its own: the recorder runs them on what it records, ``navloop replay
--foxglove`` on what a bag holds (``command.py``)."""
