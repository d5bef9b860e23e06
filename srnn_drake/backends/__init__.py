"""The two ways to run the online loop, on the same core code and metrics.

``drake``: the Diagram of ``srnn_drake.builder`` on the simulated LWR station
(``backends/drake.py``). ``kinematic``: a 2-D point tool that follows the plan
and stops at obstacles (``backends/kinematic.py``, ``backends/point_tool.py``),
in seconds instead of minutes. ``network_setup`` builds what both start from.
``live`` runs the Drake Diagram at real time in Meshcat, obstacles changed by hand.
"""
