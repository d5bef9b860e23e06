"""The kinematic backend: a 2-D point tool standing in for the robot.

It drives the same online loop as the Drake backend, with the same core code
and metrics, in seconds instead of minutes.
"""
