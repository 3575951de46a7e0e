// The three VLM point formats, good and malformed: Qwen3-VL (the paper's JSON), Molmo (<point> markup,
// percent), Gemini Robotics-ER (JSON, [y, x]); every refusal says why.
#include "pointact/vlm/vlm_reply.h"

#include <gtest/gtest.h>

#include <cstring>
#include <string>

namespace pointact::vlm {
namespace {

bool parse(const std::string& s, VlmReply* r, std::string* err, ReplyFormat f = ReplyFormat::kQwen3Vl) {
  char e[160] = {};
  const bool ok = parse_vlm_reply(f, s.data(), s.size(), r, e, sizeof e);
  *err = e;
  return ok;
}

TEST(VlmReplyQwen3Vl, ParsesThePapersFormatFencedOrNot) {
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

TEST(VlmReplyQwen3Vl, RejectsEverythingElseWithAReason) {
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
      // Hostile input found in review: an escaped NUL or control character, and repeated keys that a
      // last-wins parser would resolve differently from a first-wins one.
      {"[{\"point_2d\": [1, 2], \"label\": \"a\\u0000b\", \"role\": \"target\"}," + p + "]", "label must be a string"},
      {"[{\"point_2d\": [1, 2], \"label\": \"a\\u001Bb\", \"role\": \"target\"}," + p + "]", "label must be a string"},
      {"[{\"point_2d\": [1, 2], \"point_2d\": [500, 500], \"role\": \"target\"}," + p + "]",
       "duplicate key \"point_2d\""},
      {"[{\"point_2d\": [1, 2], \"role\": \"placement\", \"role\": \"target\"}," + p + "]", "duplicate key \"role\""},
      {"[{\"point_2d\": [1, 2], \"label\": \"a\", \"label\": \"b\", \"role\": \"target\"}," + p + "]",
       "duplicate key \"label\""},
      {"[" + t + "," + p + std::string("]\0", 2), "a NUL byte in the reply (at byte"},
  };
  for (const auto& c : cases) {
    VlmReply r;
    std::string err;
    EXPECT_FALSE(parse(c.text, &r, &err)) << c.text;
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.text << " -> " << err;
  }
}

TEST(VlmReplyGeminiEr, PointsAreYFirstAndTheOrderGivesTheRole) {
  VlmReply r;
  std::string err;
  const std::string body =
      "[{\"point\": [300, 512], \"label\": \"red cube\"}, {\"point\": [900, 100], \"label\": \"plate\"}]";
  ASSERT_TRUE(parse(body, &r, &err, ReplyFormat::kGeminiEr)) << err;
  EXPECT_DOUBLE_EQ(r.points[0].x, 512);
  EXPECT_DOUBLE_EQ(r.points[0].y, 300);
  EXPECT_EQ(r.points[0].role, 0);
  EXPECT_STREQ(r.points[0].label, "red cube");
  EXPECT_DOUBLE_EQ(r.points[1].x, 100);
  EXPECT_EQ(r.points[1].role, 1);
  ASSERT_TRUE(parse("```json\n" + body + "\n```", &r, &err, ReplyFormat::kGeminiEr)) << err;
  const struct {
    std::string text, expect;
  } bad[] = {
      {"[{\"point\": [300, 512], \"label\": \"cube\"}]", "found 1 entry"},
      {"[{\"point\": [300], \"label\": \"a\"}, {\"point\": [1, 2]}]", "point must be [y, x]"},
      {"[{\"point_2d\": [300, 512]}, {\"point\": [1, 2]}]", "unknown key"},
      {"[{\"label\": \"a\"}, {\"point\": [1, 2]}]", "lacks point"},
      {"Here: [{\"point\": [1, 2]}, {\"point\": [3, 4]}]", "expected a JSON array"},
      {"[{\"point\": [1, 2]}, {\"point\": [3, 4]}, {\"point\": [5, 6]}]", "more than two"},
      {"[{\"point\": [1, 2], \"point\": [7, 8]}, {\"point\": [3, 4]}]", "duplicate key \"point\""},
      {"[{\"point\": [1, 2], \"label\": \"a\", \"label\": \"b\"}, {\"point\": [3, 4]}]", "duplicate key \"label\""},
      {"[{\"point\": [1, 2], \"label\": \"\\u0000\"}, {\"point\": [3, 4]}]", "label must be a string"},
  };
  for (const auto& c : bad) {
    EXPECT_FALSE(parse(c.text, &r, &err, ReplyFormat::kGeminiEr)) << c.text;
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.text << " -> " << err;
  }
  // The paper's Qwen3-VL answer is not a Gemini answer, and the other way round.
  EXPECT_FALSE(parse("[{\"point_2d\": [1, 2], \"role\": \"target\"}, {\"point_2d\": [3, 4], \"role\": \"placement\"}]",
                     &r, &err, ReplyFormat::kGeminiEr));
  EXPECT_FALSE(parse(body, &r, &err, ReplyFormat::kQwen3Vl));
}

TEST(VlmReplyMolmo, PercentPointsInMarkupInEitherForm) {
  VlmReply r;
  std::string err;
  ASSERT_TRUE(
      parse("<point x=\"51.2\" y=\"30.0\" alt=\"red cube\">red cube</point>\n"
            "<point x=\"10\" y=\"90.5\" alt=\"plate\">plate</point>",
            &r, &err, ReplyFormat::kMolmo))
      << err;
  EXPECT_DOUBLE_EQ(r.points[0].x, 512);
  EXPECT_DOUBLE_EQ(r.points[0].y, 300);
  EXPECT_EQ(r.points[0].role, 0);
  EXPECT_STREQ(r.points[0].label, "red cube");
  EXPECT_DOUBLE_EQ(r.points[1].y, 905);
  EXPECT_EQ(r.points[1].role, 1);
  ASSERT_TRUE(parse(" <points x1=\"51.2\" y1=\"30\" x2=\"10\" y2=\"90.5\" alt=\"cube, plate\">cube, plate</points> ",
                    &r, &err, ReplyFormat::kMolmo))
      << err;
  EXPECT_EQ(r.count, 2);
  EXPECT_DOUBLE_EQ(r.points[1].x, 100);
  const struct {
    std::string text, expect;
  } bad[] = {
      {"<point x=\"51.2\" y=\"30.0\" alt=\"cube\">cube</point>", "found 1 entry"},
      {"The cube is at <point x=\"1\" y=\"2\">a</point><point x=\"3\" y=\"4\">b</point>", "expected <point"},
      {"<point x=\"1\">a</point><point x=\"3\" y=\"4\">b</point>", "lacks x or y"},
      {"<point x=\"abc\" y=\"2\">a</point><point x=\"3\" y=\"4\">b</point>", "not a finite number"},
      {"<point x=\"1\" y=\"2\">a<point x=\"3\" y=\"4\">b</point>", "expected </point>"},
      {"<point x=\"1\" y=\"2\" z=\"5\">a</point><point x=\"3\" y=\"4\">b</point>", "unknown attribute"},
      {"<points x1=\"1\" y1=\"2\" x3=\"3\" y2=\"4\">a</points>", "x1 y1 x2 y2"},
      {"<point x=\"1\" y=\"2\">a</point><point x=\"3\" y=\"4\">b</point><point x=\"5\" y=\"6\">c</point>",
       "more than two"},
      {"<point x=\"1\" y=\"2\">a</point><point x=\"3\" y=\"4\">b", "expected </point>"},
      {"<point x=\"0x10\" y=\"2\">a</point><point x=\"3\" y=\"4\">b</point>", "not a finite number"},
      {"<point x=\" 10\" y=\"2\">a</point><point x=\"3\" y=\"4\">b</point>", "not a finite number"},
      {"<point x=\"0." + std::string(200, '0') + "1e66\" y=\"2\">a</point><point x=\"3\" y=\"4\">b</point>",
       "malformed attribute"},
      {"<point x=\"1\" y=\"2\" x=\"50\">a</point><point x=\"3\" y=\"4\">b</point>", "duplicate attribute"},
      {"<point x=\"1\" y=\"2\" alt=\"a\" alt=\"b\">a</point><point x=\"3\" y=\"4\">b</point>", "duplicate attribute"},
      {"<points x1=\"1\" y1=\"2\" x2=\"3\" y2=\"4\" y2=\"9\">a</points>", "duplicate attribute"},
      {"<point x=\"1\" y=\"2\">a" + std::string(1, '\0') + "b</point><point x=\"3\" y=\"4\">b</point>",
       "a NUL byte in the reply"},
  };
  for (const auto& c : bad) {
    EXPECT_FALSE(parse(c.text, &r, &err, ReplyFormat::kMolmo)) << c.text;
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.text << " -> " << err;
  }
}

TEST(ReplyFormat, NamesRoundTripAndPromptsTakeTheTask) {
  for (int i = 0; i < kNumReplyFormats; ++i) {
    ReplyFormat f;
    ASSERT_TRUE(reply_format_from_name(reply_format_name(static_cast<ReplyFormat>(i)), &f));
    EXPECT_EQ(static_cast<int>(f), i);
    EXPECT_NE(std::string(default_prompt(f)).find("{task}"), std::string::npos);
  }
  ReplyFormat f;
  EXPECT_FALSE(reply_format_from_name("qwen2vl", &f));
  const std::string p = fill_prompt(default_prompt(ReplyFormat::kQwen3Vl), "put the red cube on the plate");
  EXPECT_EQ(p.rfind("Task: \"put the red cube on the plate\"\n", 0), 0u);
  EXPECT_NE(p.find("Output ONLY a JSON array with exactly two entries, no extra text:"), std::string::npos);
}

}  // namespace
}  // namespace pointact::vlm
