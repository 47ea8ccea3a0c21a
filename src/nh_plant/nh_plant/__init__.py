"""Plant simulator for the four nonholonomic systems: true dynamics, publishes JointState and Odometry at 500 Hz."""
