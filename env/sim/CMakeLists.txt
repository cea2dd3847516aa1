# the environment: PID (control_toolbox rules), arm model (shared, constant), env (per-env data),
# tasks, and the batch on a worker pool.
add_library(armenv_sim STATIC
  action_modes.cc
  arm_model.cc
  batch.cc
  controller.cc
  env.cc
  env_config.cc
  pid.cc
  randomize.cc
  scene.cc
  policy.cc
  task.cc
  task_none.cc
  task_reach.cc
  task_track.cc
  task_object.cc
  task_push.cc
  task_pick_place.cc
  task_lift.cc
)
target_include_directories(armenv_sim PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_sim
  PUBLIC armenv_core armenv_controllers armenv_model armenv_textio Threads::Threads
  PRIVATE armenv_yaml yaml-cpp tinyxml2::tinyxml2 armenv_warnings)

# headless rollouts into HDF5 (armenv rollout); separate so the server does not link HDF5, and
# the one part of env/sim that renders (camera images in the datasets)
if(NOT ARMENV_HAVE_ROLLOUT)
  return()
endif()
# the datasets: dataset.cc the writer, dataset/ one file per layout, the merge, the readers, the
# digests, the output files and the HDF5 helpers they share (dataset/hdf5.h, dataset/layout.h)
add_library(armenv_rollout STATIC
  rollout.cc
  policy_process.cc
  dataset.cc
  dataset/armenv.cc
  dataset/robomimic.cc
  dataset/minari.cc
  dataset/merge.cc
  dataset/read.cc
  dataset/digest.cc
  dataset/output.cc
  dataset/hdf5.cc
)
target_compile_definitions(armenv_rollout PRIVATE ARMENV_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
target_include_directories(armenv_rollout PUBLIC ${ARMENV_INCLUDES})
target_include_directories(armenv_rollout SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(armenv_rollout PUBLIC armenv_sim PRIVATE armenv_render ${HDF5_C_LIBRARIES} nlohmann_json::nlohmann_json armenv_warnings)
