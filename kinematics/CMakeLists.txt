duet_add_module(kinematics
  DEPS Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS urdfdom::urdfdom_model)
