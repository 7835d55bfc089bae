// The API's error details and page tokens as functions (server/api_error.h, page_token.h); the
// whole path through the real server is tests/integration/api_contract_test.cc.
#include "server/api_error.h"

#include <gtest/gtest.h>

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "server/page_token.h"

namespace covplan::server {
namespace {

TEST(ApiError, MessagesShowNoServerPath) {
  SetServerPaths({{"/srv/covplan-data", "<data dir>"}});
  EXPECT_EQ(RedactPaths("cannot open /srv/covplan-data/covplan.sqlite: busy"),
            "cannot open <data dir>/covplan.sqlite: busy");
  EXPECT_EQ(RedactPaths("unknown sensor profile 'x' (looked for /usr/share/covplan/data/x.json)"),
            "unknown sensor profile 'x' (looked for <server path>)");
  EXPECT_EQ(RedactPaths("read '/etc/passwd'"), "read '<server path>'");
  // Names, units and single slashes stay.
  for (const char* kept : {"no model projects/p/models/m1", "speed 1 m/s", "route / speed", "a/b",
                           "see docs/api.md"}) {
    EXPECT_EQ(RedactPaths(kept), kept);
  }
  // A relative folder is no path to hide ("data" is in "metadata"), and a name that contains
  // its path ends the replacing.
  SetServerPaths({{"data", "<data dir>"}, {"/srv/d", "</srv/d>"}});
  EXPECT_EQ(RedactPaths("authorization metadata"), "authorization metadata");
  EXPECT_EQ(RedactPaths("at /srv/d and /srv/d"), "at </srv/d> and </srv/d>");
  SetServerPaths({});
}

TEST(ApiError, EveryErrorGetsAReasonAndFieldErrorsNameTheirField) {
  auto details = [](const grpc::Status& s) {
    google::rpc::Status status;
    EXPECT_TRUE(status.ParseFromString(s.error_details()));
    return status;
  };
  const auto plain = details(ToGrpc(absl::NotFoundError("no job projects/p/jobs/j")));
  ASSERT_EQ(plain.details_size(), 1);
  google::rpc::ErrorInfo info;
  ASSERT_TRUE(plain.details(0).UnpackTo(&info));
  EXPECT_EQ(info.reason(), "NOT_FOUND");
  EXPECT_EQ(info.domain(), "covplan.dev");
  EXPECT_EQ(plain.code(), static_cast<int>(grpc::StatusCode::NOT_FOUND));

  const grpc::Status field = ToGrpc(FieldError("header.sha256", "bad digest", "INVALID_CHECKSUM"));
  EXPECT_EQ(field.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(field.error_message(), "bad digest");
  bool has_info = false, has_field = false;
  const google::rpc::Status field_details = details(field);
  for (const auto& any : field_details.details()) {
    google::rpc::BadRequest bad;
    if (any.UnpackTo(&info)) has_info = info.reason() == "INVALID_CHECKSUM";
    if (any.UnpackTo(&bad)) {
      has_field =
          bad.field_violations_size() == 1 && bad.field_violations(0).field() == "header.sha256";
    }
  }
  EXPECT_TRUE(has_info && has_field);
  EXPECT_EQ(ErrorReason(WithReason(absl::InternalError("x"), "R", {{"k", "v"}})), "R");
  EXPECT_TRUE(ToGrpc(absl::OkStatus()).ok());
}

TEST(PageToken, RoundTripsAndRefusesAnotherListOrAChange) {
  const PageScope scope{"p", "state=RUNNING"};
  const std::string token = EncodePageToken(scope, {1234, "projects/p/jobs/j9"});
  auto back = DecodePageToken(token, scope);
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_TRUE(back->has_value());
  EXPECT_EQ((*back)->create_time_unix_ms, 1234);
  EXPECT_EQ((*back)->name, "projects/p/jobs/j9");
  EXPECT_FALSE(DecodePageToken("", scope)->has_value());
  for (const PageScope& other : {PageScope{"q", "state=RUNNING"}, PageScope{"p", ""}}) {
    EXPECT_EQ(ErrorReason(DecodePageToken(token, other).status()), "INVALID_PAGE_TOKEN");
  }
  int refused = 0;
  for (size_t i = 0; i < token.size(); ++i) {  // any one character changed: refused, or (the
    std::string changed = token;               // last one's unused bits) the same place
    changed[i] = changed[i] == 'A' ? 'B' : 'A';
    auto s = DecodePageToken(changed, scope);
    if (!s.ok()) {
      EXPECT_EQ(ErrorReason(s.status()), "INVALID_PAGE_TOKEN");
      ++refused;
      continue;
    }
    ASSERT_TRUE(s->has_value()) << i;
    EXPECT_EQ((*s)->name, "projects/p/jobs/j9") << i;
    EXPECT_EQ((*s)->create_time_unix_ms, 1234) << i;
  }
  EXPECT_GE(refused, static_cast<int>(token.size()) - 1);
  EXPECT_EQ(*ResolvePageSize(0), kDefaultPageSize);
  EXPECT_EQ(*ResolvePageSize(1 << 30), kMaxPageSize);
  EXPECT_EQ(ErrorReason(ResolvePageSize(-1).status()), "INVALID_PAGE_SIZE");
}

}  // namespace
}  // namespace covplan::server
