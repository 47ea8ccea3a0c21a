"""M'Closkey-Murray rho-exponential kinematic stabilizer node: publishes the desired reduced
velocity and its derivative.
"""
