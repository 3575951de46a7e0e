#include "pointact/pipeline/vlm_reply.h"

#include <gtest/gtest.h>

#include <cstring>
#include <string>

namespace pointact::pipeline {
namespace {

bool parse(const std::string& s, VlmReply* r, std::string* err) {
  char e[160] = {};
  const bool ok = parse_vlm_reply(s.data(), s.size(), r, e, sizeof e);
  *err = e;
  return ok;
}

TEST(VlmReply, ParsesThePapersFormatFencedOrNot) {
  VlmReply r;
  std::string err;
  const std::string body =
      "[\n  {\"point_2d\": [512, 300.5], \"label\": \"red \\\"cube\\\"\", \"role\": \"target\"},\n"
      "  {\"role\": \"placement\", \"point_2d\": [100, 900], \"label\": \"plate\"}\n]";
  ASSERT_TRUE(parse(body, &r, &err)) << err;
  EXPECT_EQ(r.count, 2);
  EXPECT_EQ(r.points[0].role, 0);
  EXPECT_DOUBLE_EQ(r.points[0].x, 512);
  EXPECT_DOUBLE_EQ(r.points[0].y, 300.5);
  EXPECT_STREQ(r.points[0].label, "red \"cube\"");
  EXPECT_EQ(r.points[1].role, 1);
  EXPECT_DOUBLE_EQ(r.points[1].y, 900);
  ASSERT_TRUE(parse("```json\n" + body + "\n```\n", &r, &err)) << err;
  ASSERT_TRUE(parse("```" + body + "```", &r, &err)) << err;
  // Python's json.dumps escapes non-ASCII and control characters.
  ASSERT_TRUE(
      parse("[{\"point_2d\": [1, 2], \"label\": \"caf\\u00e9\\tmug\", \"role\": \"target\"},"
            " {\"point_2d\": [3, 4], \"label\": \"tray\", \"role\": \"placement\"}]",
            &r, &err))
      << err;
  EXPECT_STREQ(r.points[0].label, "caf? mug");
}

TEST(VlmReply, RejectsEverythingElseWithAReason) {
  const std::string t = "{\"point_2d\": [1, 2], \"role\": \"target\"}";
  const std::string p = "{\"point_2d\": [3, 4], \"role\": \"placement\"}";
  const struct {
    std::string text, expect;
  } cases[] = {
      {"", "expected a JSON array"},
      {"Sure! Here are the points: [" + t + "," + p + "]", "expected a JSON array"},
      {"[" + t + "," + p + "] thanks", "trailing text"},
      {"[" + t + "," + p, "expected ',' or ']'"},
      {"[" + t + "]", "exactly one \"target\" and one \"placement\""},
      {"[" + t + "," + t + "]", "both entries have role \"target\""},
      {"[{\"point_2d\": [1, 2], \"label\": \"a\\q\", \"role\": \"target\"}," + p + "]", "label must be a string"},
      {"[" + t + "," + p + "," + t + "]", "more than two"},
      {"[{\"point_2d\": [1], \"role\": \"target\"}," + p + "]", "point_2d must be [x, y]"},
      {"[{\"point_2d\": [1, NaN], \"role\": \"target\"}," + p + "]", "point_2d must be [x, y]"},
      {"[{\"point_2d\": [1, 1e999], \"role\": \"target\"}," + p + "]", "point_2d must be [x, y]"},
      {"[{\"point_2d\": [1, 2], \"role\": \"goal\"}," + p + "]", "role must be"},
      {"[{\"point_2d\": [1, 2]}," + p + "]", "lacks point_2d or role"},
      {"[{\"point_2d\": [1, 2], \"role\": \"target\", \"z\": 3}," + p + "]", "unknown key"},
      {"```json\n[" + t + "," + p + "]", "unterminated"},
  };
  for (const auto& c : cases) {
    VlmReply r;
    std::string err;
    EXPECT_FALSE(parse(c.text, &r, &err)) << c.text;
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.text << " -> " << err;
  }
}

}  // namespace
}  // namespace pointact::pipeline
