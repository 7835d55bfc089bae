# The robot-side and BIM-side client library for the service (links gRPC).
add_library(covplan_remote STATIC remote/connection.cc remote/error_details.cc
  remote/remote_client.cc)
covplan_headers(covplan_remote PUBLIC client/remote)
target_compile_options(covplan_remote PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_remote PUBLIC covplan_service_proto covplan_util)

# Command-line flags without CLI11's header (client/flags/flags.h): flags.cc is the one file of
# the CLI and the robot simulator that compiles CLI11.
add_library(covplan_flags STATIC flags/flags.cc)
covplan_headers(covplan_flags PUBLIC client/flags)
target_compile_options(covplan_flags PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_flags PRIVATE CLI11::CLI11)

# The model and conversion flags of the CLI, also the simulator's (--model).
add_library(covplan_model_flags STATIC cli/model_flags.cc)
covplan_headers(covplan_model_flags PUBLIC client/cli/model_flags.h)
target_compile_options(covplan_model_flags PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_model_flags PUBLIC covplan_model covplan_flags PRIVATE absl::str_format)

add_executable(covplan
  cli/main.cc
  cli/convert_command.cc
  cli/generate_command.cc
  cli/progress_printer.cc
  cli/viewpoint_flags.cc
  cli/viewpoints_command.cc
  cli/plan_command.cc
  cli/remote_commands.cc
)
covplan_headers(covplan PRIVATE client/cli)
target_compile_options(covplan PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan PRIVATE covplan_plan covplan_model covplan_model_flags
  covplan_flags covplan_remote absl::str_format)

# The robot side: session library and the simulator.
add_library(covplan_robot STATIC robot/robot_session.cc)
covplan_headers(covplan_robot PUBLIC client/robot)
target_compile_options(covplan_robot PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_robot PUBLIC covplan_remote covplan_service_proto)

add_executable(covplan-robot robot/simulate_main.cc)
target_compile_options(covplan-robot PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan-robot PRIVATE covplan_robot covplan_execution covplan_model_flags
  covplan_flags)
