#include "pointact/vlm/vlm_reply.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace pointact::vlm {

namespace {

struct Cursor {
  const char* begin;
  const char* p;
  const char* end;
  char* err;
  std::size_t cap;
  bool fail(const char* what) {
    std::snprintf(err, cap, "VLM reply: %s (at byte %ld)", what, static_cast<long>(p - begin));
    return false;
  }
};

void skip_ws(Cursor& c) {
  while (c.p < c.end && (*c.p == ' ' || *c.p == '\n' || *c.p == '\r' || *c.p == '\t')) ++c.p;
}

bool expect(Cursor& c, char ch) {
  skip_ws(c);
  if (c.p >= c.end || *c.p != ch) return false;
  ++c.p;
  return true;
}

// A JSON string without escapes beyond \" \\ \/ (labels are object names); copied truncated to cap.
bool read_string(Cursor& c, char* out, std::size_t cap) {
  skip_ws(c);
  if (c.p >= c.end || *c.p != '"') return false;
  ++c.p;
  std::size_t n = 0;
  while (c.p < c.end && *c.p != '"') {
    char ch = *c.p++;
    if (ch == '\\') {
      if (c.p >= c.end) return false;
      ch = *c.p++;
      switch (ch) {
        case '"':
        case '\\':
        case '/':
          break;
        case 'b':
        case 'f':
        case 'n':
        case 'r':
        case 't':
          ch = ' ';
          break;
        case 'u': {  // \uXXXX: labels are only shown, so a non-ASCII character becomes '?'
          unsigned code = 0;
          for (int i = 0; i < 4; ++i) {
            if (c.p >= c.end || std::strchr("0123456789abcdefABCDEF", *c.p) == nullptr) return false;
            const char h = *c.p++;
            code = code * 16 + static_cast<unsigned>(h <= '9' ? h - '0' : (h | 0x20) - 'a' + 10);
          }
          // An escaped control character (\u0000 above all) would cut or garble the label downstream.
          if (code < 0x20 || code == 0x7f) return false;
          ch = code < 0x80 ? static_cast<char>(code) : '?';
          break;
        }
        default:
          return false;
      }
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      return false;
    }
    if (n + 1 < cap) out[n++] = ch;
  }
  if (c.p >= c.end) return false;
  ++c.p;
  if (cap > 0) out[n] = '\0';
  return true;
}

bool read_number(Cursor& c, double* v) {
  skip_ws(c);
  char buf[40];
  std::size_t n = 0;
  while (c.p < c.end && n + 1 < sizeof buf && (std::strchr("+-.eE0123456789", *c.p) != nullptr)) buf[n++] = *c.p++;
  buf[n] = '\0';
  if (n == 0) return false;
  char* endp = nullptr;
  *v = std::strtod(buf, &endp);
  return endp == buf + n && std::isfinite(*v);
}

bool read_qwen_point(Cursor& c, VlmPoint* pt) {
  if (!expect(c, '{')) return c.fail("expected '{'");
  bool have_point = false, have_role = false, have_label = false;
  for (bool first = true;; first = false) {
    skip_ws(c);
    if (c.p < c.end && *c.p == '}') {
      ++c.p;
      break;
    }
    if (!first && !expect(c, ',')) return c.fail("expected ',' or '}'");
    char key[32];
    if (!read_string(c, key, sizeof key) || !expect(c, ':')) return c.fail("expected a \"key\":");
    // A repeated key is refused, not last-wins: two readers of the reply must never disagree on it.
    if (std::strcmp(key, "point_2d") == 0) {
      if (have_point) return c.fail("duplicate key \"point_2d\"");
      if (!expect(c, '[') || !read_number(c, &pt->x) || !expect(c, ',') || !read_number(c, &pt->y) || !expect(c, ']')) {
        return c.fail("point_2d must be [x, y] with two finite numbers");
      }
      have_point = true;
    } else if (std::strcmp(key, "label") == 0) {
      if (have_label) return c.fail("duplicate key \"label\"");
      if (!read_string(c, pt->label, sizeof pt->label)) return c.fail("label must be a string");
      have_label = true;
    } else if (std::strcmp(key, "role") == 0) {
      if (have_role) return c.fail("duplicate key \"role\"");
      char role[32];
      if (!read_string(c, role, sizeof role)) return c.fail("role must be a string");
      if (std::strcmp(role, "target") == 0) {
        pt->role = 0;
      } else if (std::strcmp(role, "placement") == 0) {
        pt->role = 1;
      } else {
        return c.fail("role must be \"target\" or \"placement\"");
      }
      have_role = true;
    } else {
      return c.fail("unknown key (expected point_2d, label, role)");
    }
  }
  if (!have_point || !have_role) return c.fail("an entry lacks point_2d or role");
  return true;
}

// {"point": [y, x], "label": "..."}: Gemini Robotics-ER's order is y first.
bool read_gemini_point(Cursor& c, VlmPoint* pt) {
  if (!expect(c, '{')) return c.fail("expected '{'");
  bool have_point = false, have_label = false;
  for (bool first = true;; first = false) {
    skip_ws(c);
    if (c.p < c.end && *c.p == '}') {
      ++c.p;
      break;
    }
    if (!first && !expect(c, ',')) return c.fail("expected ',' or '}'");
    char key[32];
    if (!read_string(c, key, sizeof key) || !expect(c, ':')) return c.fail("expected a \"key\":");
    if (std::strcmp(key, "point") == 0) {
      if (have_point) return c.fail("duplicate key \"point\"");
      if (!expect(c, '[') || !read_number(c, &pt->y) || !expect(c, ',') || !read_number(c, &pt->x) || !expect(c, ']')) {
        return c.fail("point must be [y, x] with two finite numbers");
      }
      have_point = true;
    } else if (std::strcmp(key, "label") == 0) {
      if (have_label) return c.fail("duplicate key \"label\"");
      if (!read_string(c, pt->label, sizeof pt->label)) return c.fail("label must be a string");
      have_label = true;
    } else {
      return c.fail("unknown key (expected point, label)");
    }
  }
  if (!have_point) return c.fail("an entry lacks point");
  return true;
}

// A JSON array of two entries (Qwen3-VL and Gemini Robotics-ER), optionally in a Markdown fence.
bool parse_json_points(ReplyFormat format, Cursor& c, VlmReply* out) {
  skip_ws(c);
  // VLMs like to wrap JSON in a Markdown fence; accept exactly ```json ... ``` or ``` ... ```.
  bool fenced = false;
  if (c.end - c.p >= 3 && std::strncmp(c.p, "```", 3) == 0) {
    c.p += 3;
    if (c.end - c.p >= 4 && std::strncmp(c.p, "json", 4) == 0) c.p += 4;
    fenced = true;
  }
  if (!expect(c, '[')) return c.fail("expected a JSON array");
  for (bool first = true;; first = false) {
    skip_ws(c);
    if (c.p < c.end && *c.p == ']') {
      ++c.p;
      break;
    }
    if (!first && !expect(c, ',')) return c.fail("expected ',' or ']'");
    if (out->count == 2) return c.fail("more than two entries");
    VlmPoint* pt = &out->points[out->count];
    const bool ok = format == ReplyFormat::kQwen3Vl ? read_qwen_point(c, pt) : read_gemini_point(c, pt);
    if (!ok) return false;
    if (format == ReplyFormat::kGeminiEr) pt->role = out->count;  // the prompt asks for target, then placement
    ++out->count;
  }
  skip_ws(c);
  if (fenced) {
    if (c.end - c.p < 3 || std::strncmp(c.p, "```", 3) != 0) return c.fail("unterminated ``` fence");
    c.p += 3;
    skip_ws(c);
  }
  if (c.p != c.end) return c.fail("trailing text after the array");
  return true;
}

// name="value" inside a tag; the value must be a finite number (coordinates) or any text (alt).
bool read_attribute(Cursor& c, char* name, std::size_t name_cap, char* value, std::size_t value_cap) {
  skip_ws(c);
  std::size_t n = 0;
  while (c.p < c.end && ((*c.p >= 'a' && *c.p <= 'z') || (*c.p >= '0' && *c.p <= '9') || *c.p == '_')) {
    if (n + 1 < name_cap) name[n++] = *c.p;
    ++c.p;
  }
  name[n] = '\0';
  if (n == 0 || !expect(c, '=') || c.p >= c.end || *c.p != '"') return false;
  ++c.p;
  std::size_t v = 0;
  while (c.p < c.end && *c.p != '"') {
    if (static_cast<unsigned char>(*c.p) < 0x20 && *c.p != '\t') return false;
    if (v + 1 >= value_cap) return false;  // longer than any coordinate or label we keep
    value[v++] = *c.p;
    ++c.p;
  }
  if (c.p >= c.end) return false;
  ++c.p;
  value[v] = '\0';
  return true;
}

bool number_of(const char* text, double* v) {
  for (const char* q = text; *q != '\0'; ++q) {
    if (std::strchr("+-.eE0123456789", *q) == nullptr) return false;  // no hex, no spaces, no words
  }
  char* endp = nullptr;
  *v = std::strtod(text, &endp);
  return endp != text && *endp == '\0' && std::isfinite(*v);
}

// Molmo: <point x="10.5" y="20.3" alt="cup">cup</point> (twice: target, then placement) or one
// <points x1="…" y1="…" x2="…" y2="…" alt="…">…</points>; coordinates in percent of the image.
bool parse_molmo_points(Cursor& c, VlmReply* out) {
  for (;;) {
    skip_ws(c);
    if (c.p >= c.end) break;
    if (out->count == 2) return c.fail("more than two points");
    if (*c.p != '<') return c.fail("expected <point ...> or <points ...>");
    ++c.p;
    const bool multi = c.end - c.p >= 6 && std::strncmp(c.p, "points", 6) == 0;
    if (!multi && !(c.end - c.p >= 5 && std::strncmp(c.p, "point", 5) == 0)) {
      return c.fail("expected <point ...> or <points ...>");
    }
    c.p += multi ? 6 : 5;
    double xs[2] = {NAN, NAN}, ys[2] = {NAN, NAN};
    char alt[64] = {};
    bool have_alt = false;
    for (;;) {
      skip_ws(c);
      if (c.p < c.end && *c.p == '>') {
        ++c.p;
        break;
      }
      char name[16], value[128];
      if (!read_attribute(c, name, sizeof name, value, sizeof value)) return c.fail("malformed attribute");
      double v = 0;
      const bool coord = name[0] == 'x' || name[0] == 'y';
      int index = 0;
      if (coord && multi) {
        if (name[1] < '1' || name[1] > '2' || name[2] != '\0') return c.fail("<points> takes x1 y1 x2 y2");
        index = name[1] - '1';
      } else if (coord && name[1] != '\0') {
        return c.fail("<point> takes x and y");
      }
      if (coord) {
        double& slot = (name[0] == 'x' ? xs : ys)[index];
        if (!std::isnan(slot)) return c.fail("duplicate attribute");
        if (!number_of(value, &v)) return c.fail("a coordinate is not a finite number");
        slot = v;
      } else if (std::strcmp(name, "alt") == 0) {
        if (have_alt) return c.fail("duplicate attribute");
        have_alt = true;
        std::snprintf(alt, sizeof alt, "%.63s", value);  // labels are only shown: truncated is fine
      } else {
        return c.fail("unknown attribute (expected x, y, alt)");
      }
    }
    const char* close = multi ? "</points>" : "</point>";
    const std::size_t close_len = std::strlen(close);
    const char* label_begin = c.p;
    while (c.p < c.end && *c.p != '<') ++c.p;
    if (c.end - c.p < static_cast<std::ptrdiff_t>(close_len) || std::strncmp(c.p, close, close_len) != 0) {
      return c.fail(multi ? "expected </points>" : "expected </point>");
    }
    const auto label_len = static_cast<int>(c.p - label_begin);
    c.p += close_len;
    for (int i = 0; i < (multi ? 2 : 1); ++i) {
      if (!std::isfinite(xs[i]) || !std::isfinite(ys[i])) return c.fail("a point lacks x or y");
      if (out->count == 2) return c.fail("more than two points");
      VlmPoint& pt = out->points[out->count];
      pt.x = xs[i] * 10.0;  // percent → [0, 1000]
      pt.y = ys[i] * 10.0;
      pt.role = out->count;  // the prompt asks for target, then placement
      if (alt[0] != '\0') {
        std::snprintf(pt.label, sizeof pt.label, "%s", alt);
      } else {
        std::snprintf(pt.label, sizeof pt.label, "%.*s", label_len, label_begin);
      }
      ++out->count;
    }
  }
  return true;
}
}  // namespace

bool parse_vlm_reply(ReplyFormat format, const char* text, std::size_t length, VlmReply* out, char* error,
                     std::size_t cap) {
  *out = VlmReply{};
  Cursor c{text, text, text + length, error, cap};
  if (const void* nul = std::memchr(text, '\0', length); nul != nullptr) {
    c.p = static_cast<const char*>(nul);
    return c.fail("a NUL byte in the reply");
  }
  bool ok = false;
  switch (format) {
    case ReplyFormat::kQwen3Vl:
    case ReplyFormat::kGeminiEr:
      ok = parse_json_points(format, c, out);
      break;
    case ReplyFormat::kMolmo:
      ok = parse_molmo_points(c, out);
      break;
    default:
      std::snprintf(error, cap, "VLM reply: unknown reply format %d", static_cast<int>(format));
      return false;
  }
  if (!ok) return false;
  if (out->count == 2 && out->points[0].role == out->points[1].role) {
    std::snprintf(error, cap, "VLM reply: both entries have role \"%s\"; needs one \"target\" and one \"placement\"",
                  out->points[0].role == 0 ? "target" : "placement");
    return false;
  }
  if (out->count != 2) {
    std::snprintf(error, cap, "VLM reply: needs exactly one \"target\" and one \"placement\" entry, found %d entr%s",
                  out->count, out->count == 1 ? "y" : "ies");
    return false;
  }
  return true;
}

}  // namespace pointact::vlm
