#include "pointact/pipeline/vlm_reply.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace pointact::pipeline {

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
        case 'u':  // \uXXXX: labels are only shown, so a non-ASCII character becomes '?'
          for (int i = 0; i < 4; ++i) {
            if (c.p >= c.end || std::strchr("0123456789abcdefABCDEF", *c.p) == nullptr) return false;
            ++c.p;
          }
          ch = '?';
          break;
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

bool read_point(Cursor& c, VlmPoint* pt) {
  if (!expect(c, '{')) return c.fail("expected '{'");
  bool have_point = false, have_role = false;
  for (bool first = true;; first = false) {
    skip_ws(c);
    if (c.p < c.end && *c.p == '}') {
      ++c.p;
      break;
    }
    if (!first && !expect(c, ',')) return c.fail("expected ',' or '}'");
    char key[32];
    if (!read_string(c, key, sizeof key) || !expect(c, ':')) return c.fail("expected a \"key\":");
    if (std::strcmp(key, "point_2d") == 0) {
      if (!expect(c, '[') || !read_number(c, &pt->x) || !expect(c, ',') || !read_number(c, &pt->y) || !expect(c, ']')) {
        return c.fail("point_2d must be [x, y] with two finite numbers");
      }
      have_point = true;
    } else if (std::strcmp(key, "label") == 0) {
      if (!read_string(c, pt->label, sizeof pt->label)) return c.fail("label must be a string");
    } else if (std::strcmp(key, "role") == 0) {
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

}  // namespace

bool parse_vlm_reply(const char* text, std::size_t length, VlmReply* out, char* error, std::size_t cap) {
  *out = VlmReply{};
  Cursor c{text, text, text + length, error, cap};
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
    if (!read_point(c, &out->points[out->count])) return false;
    ++out->count;
  }
  skip_ws(c);
  if (fenced) {
    if (c.end - c.p < 3 || std::strncmp(c.p, "```", 3) != 0) return c.fail("unterminated ``` fence");
    c.p += 3;
    skip_ws(c);
  }
  if (c.p != c.end) return c.fail("trailing text after the array");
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

}  // namespace pointact::pipeline
