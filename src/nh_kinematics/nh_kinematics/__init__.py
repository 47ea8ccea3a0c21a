"""Kinematic descriptions shared by stabilizer and tracker: constraint maps, chained forms, actuator maps, ROS message mapping. Pure numpy; no dynamics."""
