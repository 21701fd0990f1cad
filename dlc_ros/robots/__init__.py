"""
Robot descriptions: joint names and limits, kinematics and the MJCF model.

Read by the simulator and by the controller's tools; neither part of the
math core (which never knows which arm it drives) nor of the simulator.
"""
