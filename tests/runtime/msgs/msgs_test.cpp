// The generated types are fixed-size (allocation-free takes, loans) and the text helper bounds text.
#include <gtest/gtest.h>

#include <cstring>

#include "pointact/msgs/msgs.h"

namespace pointact::msgs {
namespace {

TEST(Msgs, EveryPointactTypeIsFixedSize) {
  for (const dds_topic_descriptor_t* d :
       {&pointact_msgs_msg_dds__Grounding__desc, &pointact_msgs_msg_dds__Instruction__desc,
        &pointact_msgs_msg_dds__VlFeatures__desc, &pointact_msgs_msg_dds__RobotState__desc,
        &pointact_msgs_msg_dds__CompressedImage__desc, &pointact_msgs_msg_dds__ActionChunk__desc,
        &pointact_msgs_msg_dds__Health__desc}) {
    EXPECT_NE(d->m_flagset & DDS_TOPIC_FIXED_SIZE, 0u) << d->m_typename;
  }
  EXPECT_STREQ(pointact_msgs_msg_dds__Grounding__desc.m_typename, "pointact_msgs::msg::dds_::Grounding_");
}

TEST(Msgs, SetTextTruncatesAndZeroFills) {
  std::uint8_t field[8];
  std::memset(field, 'x', sizeof field);
  EXPECT_EQ(set_text(field, sizeof field, "abc"), 3u);
  EXPECT_EQ(std::memcmp(field, "abc\0\0\0\0\0", 8), 0);
  EXPECT_EQ(set_text(field, sizeof field, "0123456789"), 8u);
  EXPECT_EQ(std::memcmp(field, "01234567", 8), 0);
}

TEST(Msgs, ReasonNamesCoverEveryBit) {
  for (int b = 0; b < kNumReasons; ++b) EXPECT_STRNE(reason_name(b), "unknown") << b;
  EXPECT_STREQ(reason_name(kNumReasons), "unknown");
  EXPECT_EQ(1u << (kNumReasons - 1), static_cast<unsigned>(pointact_msgs_msg_Health_Constants_REASON_FEATURES_OTHER_EPISODE));
}

}  // namespace
}  // namespace pointact::msgs
