// The generated types are fixed-size (allocation-free takes, loans) and the text helper bounds text.
#include "pointact/msgs/msgs.h"

#include <gtest/gtest.h>

#include <cstring>

namespace pointact::msgs {
namespace {

TEST(Msgs, EveryPointactTypeIsFixedSize) {
  for (const dds_topic_descriptor_t* d :
       {&pointact_msgs_msg_dds__Grounding__desc, &pointact_msgs_msg_dds__Instruction__desc,
        &pointact_msgs_msg_dds__VlFeatures__desc, &pointact_msgs_msg_dds__PrefixKv__desc,
        &pointact_msgs_msg_dds__RobotState__desc, &pointact_msgs_msg_dds__CompressedImage__desc,
        &pointact_msgs_msg_dds__ActionChunk__desc, &pointact_msgs_msg_dds__Health__desc}) {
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

TEST(Msgs, ReasonEnumIsOneBitPerReasonInIdlOrder) {
  // msgs::Reason is read off the IDL; the pipeline's enum is checked against it at compile time.
  const Reason all[] = {Reason::kStateMissing,
                        Reason::kStateStale,
                        Reason::kStateInvalid,
                        Reason::kFeaturesMissing,
                        Reason::kFeaturesStale,
                        Reason::kFeaturesInvalid,
                        Reason::kInstructionMissing,
                        Reason::kGroundingMissing,
                        Reason::kGroundingOtherEpisode,
                        Reason::kGroundingMalformed,
                        Reason::kGroundingOutsideImage,
                        Reason::kGroundingNoDepth,
                        Reason::kGroundingNoFrame,
                        Reason::kDepthStale,
                        Reason::kRobotFault,
                        Reason::kHeadFailed,
                        Reason::kOverrun,
                        Reason::kFeaturesOtherEpisode,
                        Reason::kGroundingStale,
                        Reason::kOutsideWorkspace,
                        Reason::kStepLimit,
                        Reason::kGripperRange,
                        Reason::kOutputInvalid};
  ASSERT_EQ(sizeof all / sizeof all[0], static_cast<std::size_t>(kNumReasons));
  for (int b = 0; b < kNumReasons; ++b) EXPECT_EQ(bit(all[b]), 1u << b) << b;
}

}  // namespace
}  // namespace pointact::msgs
