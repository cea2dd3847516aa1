# LCM protocol tests: wire validation, server and client over memq://
armenv_add_test(net_wire_test SOURCES net_wire_test.cc LIBS armenv_net)
armenv_add_test(net_flat_msgs_test SOURCES net_flat_msgs_test.cc LIBS armenv_net)
armenv_add_test(net_server_test SOURCES net_server_test.cc LIBS armenv_net)
armenv_add_test(net_sim_test SOURCES net_sim_test.cc LIBS armenv_net_sim)
armenv_add_test(net_image_test SOURCES net_image_test.cc LIBS armenv_net_sim)
armenv_add_test(net_trust_test SOURCES net_trust_test.cc LIBS armenv_net)
armenv_add_test(net_discovery_test SOURCES net_discovery_test.cc LIBS armenv_net)
armenv_add_test(net_pool_test SOURCES net_pool_test.cc LIBS armenv_net_sim)
armenv_add_test(net_randomize_test SOURCES net_randomize_test.cc LIBS armenv_net_sim)  # issue 16
armenv_add_test(net_joint_state_log_test SOURCES net_joint_state_log_test.cc LIBS armenv_net_sim)  # issue 27
