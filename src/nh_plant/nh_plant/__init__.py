"""Plant simulator for the four nonholonomic systems: true dynamics, publishes
JointState and Odometry at 500 Hz.

The ROS-free core: :mod:`nh_plant.dynamics` (``make_plant``), the per-system
models (:mod:`~nh_plant.two_wheel`, :mod:`~nh_plant.car`,
:mod:`~nh_plant.hopping`, :mod:`~nh_plant.space_robot`), parameters
(:mod:`~nh_plant.params`), the RK4 integrator and the disturbance model.
"""
