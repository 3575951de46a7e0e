// The one error type and the one command-line number parser.
#include <gtest/gtest.h>

#include <string>

#include "pointact/core/cli.h"
#include "pointact/core/status.h"

namespace pointact {
namespace {

TEST(Status, DefaultIsOkAndAnErrorCarriesItsCodeAndMessage) {
  EXPECT_TRUE(Status().is_ok());
  EXPECT_STREQ(Status::ok().message(), "");
  const Status e = Status::error(StatusCode::kFormat, "tensor '%s' is missing", "x.weight");
  EXPECT_FALSE(e.is_ok());
  EXPECT_FALSE(static_cast<bool>(e));
  EXPECT_EQ(e.code(), StatusCode::kFormat);
  EXPECT_STREQ(e.message(), "tensor 'x.weight' is missing");
  EXPECT_STREQ(to_string(StatusCode::kFormat), "format error");
}

TEST(Status, AnErrorWithCodeOkStillReadsAsAnError) {
  const Status e = Status::error(StatusCode::kOk, "broken");
  EXPECT_FALSE(e.is_ok());
  EXPECT_EQ(e.code(), StatusCode::kInternal);
}

TEST(Status, LongMessagesAreTruncatedAndPrefixKeepsTheHead) {
  const std::string longtext(1000, 'x');
  Status e = Status::error(StatusCode::kInvalidArgument, "%s", longtext.c_str());
  EXPECT_EQ(std::string(e.message()).size(), Status::kMessageCapacity - 1);
  e.prefix("model %s: ", "m.safetensors");
  const std::string m = e.message();
  EXPECT_EQ(m.rfind("model m.safetensors: xxx", 0), 0u) << m;
  EXPECT_EQ(m.size(), Status::kMessageCapacity - 1);
  EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
}

Status fails_then_not_reached(int* reached) {
  POINTACT_RETURN_IF_ERROR(Status::error(StatusCode::kNotFound, "first"));
  *reached = 1;
  return Status::ok();
}

TEST(Status, ReturnIfErrorReturnsTheFirstError) {
  int reached = 0;
  const Status s = fails_then_not_reached(&reached);
  EXPECT_STREQ(s.message(), "first");
  EXPECT_EQ(reached, 0);
}

TEST(Cli, IntegersMustBeWholeAndInRangeAndTheErrorNamesTheOption) {
  long long v = -1;
  EXPECT_TRUE(core::parse_int("--domain", "17", 0, 232, &v).is_ok());
  EXPECT_EQ(v, 17);
  for (const char* bad : {"abc", "", "12x", "1.5", " 3", "233", "-1", "99999999999999999999999"}) {
    v = 7;
    const Status s = core::parse_int("--domain", bad, 0, 232, &v);
    EXPECT_FALSE(s.is_ok()) << bad;
    EXPECT_EQ(v, 7) << "a refused value leaves the output alone: " << bad;
    EXPECT_NE(std::string(s.message()).find("--domain: expected an integer in [0, 232]"), std::string::npos)
        << s.message();
  }
}

TEST(Cli, NumbersMustBeFiniteWholeAndInRange) {
  double v = 0;
  EXPECT_TRUE(core::parse_number("--hz", "12.5", 0, 60, &v).is_ok());
  EXPECT_EQ(v, 12.5);
  EXPECT_TRUE(core::parse_number("--hz", "1e1", 0, 60, &v).is_ok());
  EXPECT_EQ(v, 10.0);
  for (const char* bad : {"fast", "", "nan", "inf", "61", "-0.1", "5 Hz"}) {
    const Status s = core::parse_number("--hz", bad, 0, 60, &v);
    EXPECT_FALSE(s.is_ok()) << bad;
    EXPECT_NE(std::string(s.message()).find("--hz: expected a number"), std::string::npos) << s.message();
  }
}

}  // namespace
}  // namespace pointact
