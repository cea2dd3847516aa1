# LCM protocol: raw-bytes validation, transports, the server over a Backend, the C++ client.
add_library(armenv_net STATIC
  auth.cc
  client.cc
  protocol.cc
  server.cc
  server_spec.cc
  transport.cc
  wire.cc
)
target_include_directories(armenv_net PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(armenv_net PUBLIC armenv_lcm_types Threads::Threads OpenSSL::Crypto
  PRIVATE armenv_warnings)

# the server's backend on env/sim's Batch (kept apart so the protocol layer needs no MuJoCo)
add_library(armenv_net_sim STATIC sim_backend.cc)
target_include_directories(armenv_net_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(armenv_net_sim PUBLIC armenv_net armenv_sim PRIVATE armenv_warnings)
