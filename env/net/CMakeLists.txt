# LCM protocol: raw-bytes validation, transports, the server over a Backend, the C++ client.
if(NOT ARMENV_HAVE_NET)
  return()
endif()
add_library(armenv_net STATIC
  auth.cc
  discovery.cc
  pool.cc
  client.cc
  protocol.cc
  server.cc
  server_spec.cc
  spec_document.cc
  transport.cc
  wire.cc
)
target_include_directories(armenv_net PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_net PUBLIC armenv_lcm_types Threads::Threads OpenSSL::Crypto
  PRIVATE yaml-cpp armenv_warnings)

# the server's backend on env/sim's Batch (kept apart so the protocol layer needs no MuJoCo),
# its camera images drawn by env/render
if(NOT ARMENV_HAVE_RENDER)
  return()
endif()
add_library(armenv_net_sim STATIC sim_backend.cc joint_state_log.cc)
target_include_directories(armenv_net_sim PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_net_sim PUBLIC armenv_net armenv_sim armenv_render PRIVATE armenv_warnings)
