duet_add_module(collision
  DEPS duet_kinematics
  PRIVATE_DEPS fcl Qhull::qhull_r nlohmann_json::nlohmann_json)
