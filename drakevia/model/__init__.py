"""The robot model layer: configs, the Drake HumanoidModel, the standing posture, grid dynamics.

Modules: ``config`` (RobotConfig, from YAML), ``humanoid`` (HumanoidModel on a MultibodyPlant),
``loading`` (load_model, cached), ``standing`` (the start/end posture), ``drake_dynamics`` and
``batch_dynamics`` (torques, floor wrench and points on a time grid with exact derivatives)."""
