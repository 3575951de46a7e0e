#include "pointact/rig/renderer.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl3.h>
#include <dlfcn.h>
#include <link.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace pointact::rig {

namespace {

const char* kVertex = R"(#version 300 es
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
uniform mat4 u_cam_model;   // camera <- body (with the body's size scaling)
uniform mat3 u_rot_base;    // base <- body rotation, for normals
uniform vec4 u_k;           // fx, fy, ppx + 0.5, ppy + 0.5 (GL samples at pixel centres x + 0.5)
uniform vec2 u_size;
uniform vec2 u_nearfar;
out vec3 v_normal_base;
out float v_z;
void main() {
  vec4 pc = u_cam_model * vec4(a_pos, 1.0);
  float Z = pc.z, n = u_nearfar.x, f = u_nearfar.y;
  gl_Position = vec4(2.0 * (u_k.x * pc.x + u_k.z * Z) / u_size.x - Z,
                     Z - 2.0 * (u_k.y * pc.y + u_k.w * Z) / u_size.y,
                     (f + n) / (f - n) * Z - 2.0 * f * n / (f - n), Z);
  v_normal_base = u_rot_base * a_normal;
  v_z = Z;
})";

const char* kFragment = R"(#version 300 es
precision highp float;
precision highp int;
in vec3 v_normal_base;
in float v_z;
uniform vec3 u_rgb;
uniform uint u_id;
uniform vec3 u_light;
layout(location = 0) out vec4 o_color;
layout(location = 1) out uvec4 o_geom;
void main() {
  float l = 0.35 + 0.65 * max(dot(normalize(v_normal_base), u_light), 0.0);
  o_color = vec4(u_rgb * l, 1.0);
  o_geom = uvec4(uint(v_z * 1.0e6 + 0.5), u_id, 0u, 0u);
})";

struct Mesh {
  GLuint vao = 0, vbo = 0;
  GLsizei count = 0;
};

void push(std::vector<float>& v, const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
  v.insert(v.end(), {p.x(), p.y(), p.z(), n.x(), n.y(), n.z()});
}

std::vector<float> unit_box() {  // [-0.5, 0.5]^3
  std::vector<float> v;
  for (int axis = 0; axis < 3; ++axis) {
    for (float sgn : {-1.0f, 1.0f}) {
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      n[axis] = sgn;
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      Eigen::Vector3f c[4];
      const float s[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
      for (int i = 0; i < 4; ++i) {
        c[i] = 0.5f * n;
        c[i][a] = 0.5f * s[i][0];
        c[i][b] = 0.5f * s[i][1];
      }
      for (int i : {0, 1, 2, 0, 2, 3}) push(v, c[i], n);
    }
  }
  return v;
}

std::vector<float> unit_cylinder(int segments) {  // diameter 1, height 1, axis z
  std::vector<float> v;
  const float pi2 = 6.283185307f;
  for (int i = 0; i < segments; ++i) {
    const float a0 = pi2 * i / segments, a1 = pi2 * (i + 1) / segments;
    const Eigen::Vector3f p0(0.5f * std::cos(a0), 0.5f * std::sin(a0), 0),
        p1(0.5f * std::cos(a1), 0.5f * std::sin(a1), 0);
    const Eigen::Vector3f n0(std::cos(a0), std::sin(a0), 0), n1(std::cos(a1), std::sin(a1), 0);
    const Eigen::Vector3f up(0, 0, 0.5f), dn(0, 0, -0.5f);
    push(v, p0 + dn, n0), push(v, p1 + dn, n1), push(v, p1 + up, n1);
    push(v, p0 + dn, n0), push(v, p1 + up, n1), push(v, p0 + up, n0);
    push(v, up, {0, 0, 1}), push(v, p0 + up, {0, 0, 1}), push(v, p1 + up, {0, 0, 1});
    push(v, dn, {0, 0, -1}), push(v, p1 + dn, {0, 0, -1}), push(v, p0 + dn, {0, 0, -1});
  }
  return v;
}

Mesh upload(const std::vector<float>& v) {
  Mesh m;
  glGenVertexArrays(1, &m.vao);
  glBindVertexArray(m.vao);
  glGenBuffers(1, &m.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(float)), v.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  // GL takes the attribute's byte offset as a pointer.
  // NOLINTNEXTLINE(performance-no-int-to-ptr)
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<const void*>(3 * sizeof(float)));
  m.count = static_cast<GLsizei>(v.size() / 6);
  return m;
}

GLuint compile(GLenum type, const char* src, std::string* error) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    *error = std::string("shader compile failed: ") + log;
    return 0;
  }
  return s;
}

// Mesa's EGL unloads its DRI driver at eglTerminate (Mesa 22.3: swrast_dri.so, the gallium megadriver),
// and the driver leaves two 56-byte callocs that only its own data segment pointed to. Once unmapped
// they read as a leak in LeakSanitizer, in an unloaded module no suppression can name (its frames no
// longer symbolise). Keeping the driver loaded (RTLD_NODELETE) until the process exits costs nothing
// here (the rig renders until it exits) and keeps reachability true. Names are collected first: dlopen
// inside dl_iterate_phdr's callback would take the loader's lock again.
void keep_dri_drivers_loaded() {
  std::vector<std::string> drivers;
  dl_iterate_phdr(
      [](dl_phdr_info* info, std::size_t, void* out) {
        const std::string name = info->dlpi_name != nullptr ? info->dlpi_name : "";
        if (name.size() > 7 && name.compare(name.size() - 7, 7, "_dri.so") == 0) {
          static_cast<std::vector<std::string>*>(out)->push_back(name);
        }
        return 0;
      },
      &drivers);
  for (const std::string& d : drivers) (void)dlopen(d.c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
}

}  // namespace

struct Renderer::Gl {
  EGLDisplay dpy = EGL_NO_DISPLAY;
  EGLContext ctx = EGL_NO_CONTEXT;
  GLuint fbo = 0, rb_color = 0, rb_geom = 0, rb_depth = 0, program = 0;
  Mesh box, cylinder;
  GLint u_cam_model = -1, u_rot_base = -1, u_k = -1, u_size = -1, u_nearfar = -1, u_rgb = -1, u_id = -1, u_light = -1;
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;
  std::vector<std::uint32_t> geom;
  ~Gl() {
    if (dpy != EGL_NO_DISPLAY) {
      eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      if (ctx != EGL_NO_CONTEXT) eglDestroyContext(dpy, ctx);
      eglTerminate(dpy);
    }
  }
};

std::unique_ptr<Renderer> Renderer::create(int width, int height, std::string* error) {
  std::unique_ptr<Renderer> r(new Renderer());
  r->gl_ = std::make_unique<Gl>();
  Gl& g = *r->gl_;
  g.width = width;
  g.height = height;
  auto get_platform_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  std::string platform;
  if (get_platform_display != nullptr) {
    // A GPU's EGL device first (no display server needed), then Mesa's surfaceless platform (llvmpipe).
    auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto query_device_string =
        reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
    if (query_devices != nullptr && query_device_string != nullptr) {
      EGLDeviceEXT devices[8];
      EGLint n = 0;
      if (query_devices(8, devices, &n) == EGL_TRUE) {
        for (EGLint i = 0; i < n && g.dpy == EGL_NO_DISPLAY; ++i) {
          const char* ext = query_device_string(devices[i], EGL_EXTENSIONS);
          if (ext != nullptr && std::strstr(ext, "EGL_MESA_device_software") != nullptr)
            continue;  // use surfaceless for it
          EGLDisplay d = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
          if (d != EGL_NO_DISPLAY && eglInitialize(d, nullptr, nullptr) == EGL_TRUE) g.dpy = d, platform = "EGL device";
        }
      }
    }
    if (g.dpy == EGL_NO_DISPLAY) {
      EGLDisplay d = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
      if (d != EGL_NO_DISPLAY && eglInitialize(d, nullptr, nullptr) == EGL_TRUE) g.dpy = d, platform = "surfaceless";
    }
  }
  if (g.dpy == EGL_NO_DISPLAY) {
    *error = "EGL: no device or surfaceless platform display (is Mesa's libegl-mesa0 / libgl1-mesa-dri installed?)";
    return nullptr;
  }
  keep_dri_drivers_loaded();
  eglBindAPI(EGL_OPENGL_ES_API);
  const EGLint config_attrs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint num = 0;
  if (eglChooseConfig(g.dpy, config_attrs, &config, 1, &num) != EGL_TRUE || num == 0) {
    const EGLint any_attrs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_NONE};
    if (eglChooseConfig(g.dpy, any_attrs, &config, 1, &num) != EGL_TRUE || num == 0) {
      *error = "EGL: no OpenGL ES 3 config";
      return nullptr;
    }
  }
  const EGLint ctx_attrs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_NONE};
  g.ctx = eglCreateContext(g.dpy, config, EGL_NO_CONTEXT, ctx_attrs);
  if (g.ctx == EGL_NO_CONTEXT || eglMakeCurrent(g.dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, g.ctx) != EGL_TRUE) {
    *error = "EGL: cannot create or bind an OpenGL ES 3 context without a surface (EGL_KHR_surfaceless_context)";
    return nullptr;
  }
  const GLuint vs = compile(GL_VERTEX_SHADER, kVertex, error);
  const GLuint fs = vs != 0 ? compile(GL_FRAGMENT_SHADER, kFragment, error) : 0;
  if (fs == 0) return nullptr;
  g.program = glCreateProgram();
  glAttachShader(g.program, vs);
  glAttachShader(g.program, fs);
  glLinkProgram(g.program);
  GLint ok = 0;
  glGetProgramiv(g.program, GL_LINK_STATUS, &ok);
  if (!ok) {
    *error = "shader link failed";
    return nullptr;
  }
  g.u_cam_model = glGetUniformLocation(g.program, "u_cam_model");
  g.u_rot_base = glGetUniformLocation(g.program, "u_rot_base");
  g.u_k = glGetUniformLocation(g.program, "u_k");
  g.u_size = glGetUniformLocation(g.program, "u_size");
  g.u_nearfar = glGetUniformLocation(g.program, "u_nearfar");
  g.u_rgb = glGetUniformLocation(g.program, "u_rgb");
  g.u_id = glGetUniformLocation(g.program, "u_id");
  g.u_light = glGetUniformLocation(g.program, "u_light");
  g.box = upload(unit_box());
  g.cylinder = upload(unit_cylinder(48));

  glGenFramebuffers(1, &g.fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, g.fbo);
  glGenRenderbuffers(1, &g.rb_color);
  glBindRenderbuffer(GL_RENDERBUFFER, g.rb_color);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, g.rb_color);
  glGenRenderbuffers(1, &g.rb_geom);
  glBindRenderbuffer(GL_RENDERBUFFER, g.rb_geom);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32UI, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER, g.rb_geom);
  glGenRenderbuffers(1, &g.rb_depth);
  glBindRenderbuffer(GL_RENDERBUFFER, g.rb_depth);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, g.rb_depth);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    *error = "GL: offscreen framebuffer (RGBA8 + RGBA32UI + depth) incomplete";
    return nullptr;
  }
  const GLenum bufs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  glDrawBuffers(2, bufs);
  glViewport(0, 0, width, height);
  glEnable(GL_DEPTH_TEST);
  g.rgba.resize(static_cast<std::size_t>(width) * height * 4);
  g.geom.resize(static_cast<std::size_t>(width) * height * 4);
  r->description_ = std::string(reinterpret_cast<const char*>(glGetString(GL_RENDERER))) + ", EGL " + platform;
  return r;
}

Renderer::~Renderer() = default;

bool Renderer::render(const Scene& scene, RgbdFrame* out, std::string* error) {
  Gl& g = *gl_;
  const geometry::Intrinsics& k = scene.color;
  if (k.width != g.width || k.height != g.height) {
    *error = "renderer was created for another image size";
    return false;
  }
  glBindFramebuffer(GL_FRAMEBUFFER, g.fbo);
  const GLfloat bg[4] = {0.1f, 0.1f, 0.12f, 1.0f};
  const GLuint zero[4] = {0, 0, 0, 0};
  glClearBufferfv(GL_COLOR, 0, bg);
  glClearBufferuiv(GL_COLOR, 1, zero);
  glClear(GL_DEPTH_BUFFER_BIT);
  glUseProgram(g.program);
  glUniform4f(g.u_k, static_cast<float>(k.fx), static_cast<float>(k.fy), static_cast<float>(k.ppx + 0.5),
              static_cast<float>(k.ppy + 0.5));
  glUniform2f(g.u_size, static_cast<float>(k.width), static_cast<float>(k.height));
  glUniform2f(g.u_nearfar, 0.05f, 20.0f);
  const Eigen::Vector3f light = Eigen::Vector3f(0.3f, 0.2f, 1.0f).normalized();
  glUniform3f(g.u_light, light.x(), light.y(), light.z());
  const geometry::Isometry3d T_cam_base = scene.T_base_cam.inverse();
  for (const Body& b : scene.bodies) {
    Eigen::Affine3d model = T_cam_base * b.T_base_body;
    model.linear() = model.linear() * b.size_m.asDiagonal();
    const Eigen::Matrix4f m = model.matrix().cast<float>();
    const Eigen::Matrix3f rot = b.T_base_body.linear().cast<float>();
    glUniformMatrix4fv(g.u_cam_model, 1, GL_FALSE, m.data());  // Eigen is column-major, as GL wants
    glUniformMatrix3fv(g.u_rot_base, 1, GL_FALSE, rot.data());
    glUniform3f(g.u_rgb, b.rgb.x(), b.rgb.y(), b.rgb.z());
    glUniform1ui(g.u_id, b.instance_id);
    const Mesh& mesh = b.shape == Shape::kBox ? g.box : g.cylinder;
    glBindVertexArray(mesh.vao);
    glDrawArrays(GL_TRIANGLES, 0, mesh.count);
  }
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, g.width, g.height, GL_RGBA, GL_UNSIGNED_BYTE, g.rgba.data());
  glReadBuffer(GL_COLOR_ATTACHMENT1);
  glReadPixels(0, 0, g.width, g.height, GL_RGBA_INTEGER, GL_UNSIGNED_INT, g.geom.data());
  const GLenum err = glGetError();
  if (err != GL_NO_ERROR) {
    *error = "GL error " + std::to_string(err) + " while rendering";
    return false;
  }
  out->width = g.width;
  out->height = g.height;
  const std::size_t n = static_cast<std::size_t>(g.width) * g.height;
  out->rgb.resize(n * 3);
  out->depth_mm.resize(n);
  out->mask.resize(n);
  for (int row = 0; row < g.height; ++row) {
    const int v = g.height - 1 - row;  // GL rows are bottom-up
    for (int u = 0; u < g.width; ++u) {
      const std::size_t src = static_cast<std::size_t>(row) * g.width + u,
                        dst = static_cast<std::size_t>(v) * g.width + u;
      std::memcpy(&out->rgb[dst * 3], &g.rgba[src * 4], 3);
      const std::uint32_t z_um = g.geom[src * 4];
      out->depth_mm[dst] = static_cast<std::uint16_t>(std::min<std::uint32_t>((z_um + 500) / 1000, 65535));
      out->mask[dst] = static_cast<std::uint8_t>(g.geom[src * 4 + 1]);
    }
  }
  return true;
}

double depth_noise_rms_mm(const DepthNoise& n, double z_mm) {
  return z_mm * z_mm * n.subpixel / (n.focal_px * n.baseline_mm);
}

void apply_depth_noise(const DepthNoise& n, std::uint64_t seed, RgbdFrame* f) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const std::vector<std::uint16_t> clean = f->depth_mm;
  for (int v = 0; v < f->height; ++v) {
    for (int u = 0; u < f->width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * f->width + u;
      const double z = clean[i];
      if (z == 0) continue;
      bool hole = n.hole_fraction > 0 && uni(rng) < n.hole_fraction;
      if (n.edge_holes && u + 1 < f->width && v + 1 < f->height) {
        hole = hole || std::fabs(z - clean[i + 1]) > 20 || std::fabs(z - clean[i + f->width]) > 20;
      }
      const double noisy = z + depth_noise_rms_mm(n, z) * gauss(rng);
      f->depth_mm[i] = hole ? 0 : static_cast<std::uint16_t>(std::clamp(std::lround(noisy), 1L, 65535L));
    }
  }
}

}  // namespace pointact::rig
