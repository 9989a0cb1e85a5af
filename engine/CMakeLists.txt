duet_add_module(engine
  DEPS duet_kinematics duet_collision duet_trajectory
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
