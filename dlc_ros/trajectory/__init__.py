"""
Node-free desired-trajectory maths (numpy only, no rclpy).

``profiles`` time scalings, ``shapes`` the paper's lemniscate, circles and
moves with analytic velocities, ``compose`` sampled point lists with approach
moves, ``sampler`` the piecewise Hermite trajectory the controller tracks,
``validation`` the side-effect-free check of DESIGN.md section 2.1.
"""
