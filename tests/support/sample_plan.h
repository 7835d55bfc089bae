// The sample building uploaded to a project and planned from (1.5, 1.5) to SUCCEEDED on a
// running server: where the integration tests that need a plan on the server start.
#ifndef COVPLAN_TESTS_SUPPORT_SAMPLE_PLAN_H_
#define COVPLAN_TESTS_SUPPORT_SAMPLE_PLAN_H_

#include <string>

#include "absl/status/statusor.h"
#include "client/remote/remote_client.h"
#include "covplan/v1/service.pb.h"
#include "tests/support/test_meshes.h"

namespace covplan {

// A start on the sample building's ground floor.
inline v1::PlanOptions SampleOptions() {
  v1::PlanOptions o;
  o.mutable_start()->set_x(1.5);
  o.mutable_start()->set_y(1.5);
  o.set_selector("greedy");  // the service, not the selection, is under test
  return o;
}

struct SamplePlan {
  v1::Model model;  // READY
  std::string job;  // SUCCEEDED
};

inline absl::StatusOr<SamplePlan> PlanSampleBuilding(remote::RemoteClient& client,
                                                     const std::string& project) {
  auto uploaded = client.Upload(project, testing_util::DataPath("artificial_building.obj"));
  if (!uploaded.ok()) return uploaded.status();
  auto model = client.WaitForModel(uploaded->name(), 120);
  if (!model.ok()) return model.status();
  if (model->state() != v1::Model::READY) {
    return absl::InternalError("the sample building is " + v1::Model::State_Name(model->state()) +
                               ": " + model->failure_reason());
  }
  auto job = client.CreatePlanJob(model->name(), SampleOptions());
  if (!job.ok()) return job.status();
  auto done = client.Watch(job->name(), nullptr, 120);
  if (!done.ok()) return done.status();
  if (done->state() != v1::Job::SUCCEEDED) {
    return absl::InternalError("the sample plan is " + v1::Job::State_Name(done->state()) + ": " +
                               done->error());
  }
  return SamplePlan{*std::move(model), job->name()};
}

}  // namespace covplan

#endif  // COVPLAN_TESTS_SUPPORT_SAMPLE_PLAN_H_
