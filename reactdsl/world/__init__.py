"""The assembled world: robot and object models and their symbolic kinematics."""
