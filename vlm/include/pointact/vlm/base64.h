// Standard base64 (RFC 4648, with padding): the image in an OpenAI-style data URL.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace pointact::vlm {

std::string base64_encode(const std::uint8_t* data, std::size_t n);
/// False on a character outside the alphabet or a bad length/padding.
bool base64_decode(const std::string& text, std::string* out);

}  // namespace pointact::vlm
