// The one file of regiontrack that includes OSMesa/GL.
//
// Every GL entry point is fetched through OSMesaGetProcAddress into a table (Gl below) rather
// than called through the symbols libOSMesa exports: if anything else in the process links the
// glvnd libGL, its same-named symbols could win the dynamic lookup and dispatch to no context.
// The prototypes (GL_GLEXT_PROTOTYPES) are only used for their types.
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "render/font.h"
#include "render/mesh.h"
#include "render/rasterizer.h"

namespace rt {
namespace {

#define RT_GL_FUNCTIONS(X)          \
  X(ActiveTexture)                  \
  X(AttachShader)                   \
  X(BindBuffer)                     \
  X(BindFramebuffer)                \
  X(BindRenderbuffer)               \
  X(BindTexture)                    \
  X(BindVertexArray)                \
  X(BlendFunc)                      \
  X(BlitFramebuffer)                \
  X(BufferData)                     \
  X(CheckFramebufferStatus)         \
  X(Clear)                          \
  X(ClearColor)                     \
  X(CompileShader)                  \
  X(CreateProgram)                  \
  X(CreateShader)                   \
  X(CullFace)                       \
  X(DeleteShader)                   \
  X(DepthFunc)                      \
  X(DepthMask)                      \
  X(Disable)                        \
  X(DrawArrays)                     \
  X(DrawElements)                   \
  X(Enable)                         \
  X(EnableVertexAttribArray)        \
  X(FramebufferRenderbuffer)        \
  X(FrontFace)                      \
  X(GenBuffers)                     \
  X(GenFramebuffers)                \
  X(GenRenderbuffers)               \
  X(GenTextures)                    \
  X(GenVertexArrays)                \
  X(GetError)                       \
  X(GetIntegerv)                    \
  X(GetProgramInfoLog)              \
  X(GetProgramiv)                   \
  X(GetShaderInfoLog)               \
  X(GetShaderiv)                    \
  X(GetString)                      \
  X(GetUniformLocation)             \
  X(LinkProgram)                    \
  X(PixelStorei)                    \
  X(ReadPixels)                     \
  X(RenderbufferStorageMultisample) \
  X(ShaderSource)                   \
  X(TexImage2D)                     \
  X(TexParameteri)                  \
  X(Uniform1f)                      \
  X(Uniform1fv)                     \
  X(Uniform1i)                      \
  X(Uniform1iv)                     \
  X(Uniform2f)                      \
  X(Uniform3f)                      \
  X(Uniform3fv)                     \
  X(Uniform4f)                      \
  X(UniformMatrix3fv)               \
  X(UniformMatrix4fv)               \
  X(UseProgram)                     \
  X(VertexAttribPointer)            \
  X(Viewport)

/// The GL entry points used here, e.g. gl.Clear(...) calls glClear.
struct Gl {
#define RT_GL_DECLARE(name) decltype(&::gl##name) name = nullptr;
  RT_GL_FUNCTIONS(RT_GL_DECLARE)
#undef RT_GL_DECLARE
};

void LoadGl(Gl& gl) {
#define RT_GL_LOAD(name)                                                               \
  gl.name = reinterpret_cast<decltype(&::gl##name)>(OSMesaGetProcAddress("gl" #name)); \
  if (gl.name == nullptr)                                                              \
    throw std::runtime_error("OSMesa: OpenGL function gl" #name " is not available");
  RT_GL_FUNCTIONS(RT_GL_LOAD)
#undef RT_GL_LOAD
}

// ---------------------------------------------------------------------------------------------
// shaders (GLSL 3.30 core); every fragment shader writes premultiplied alpha

constexpr const char* kSolidVs = R"(#version 330 core
layout(location = 0) in vec3 a_position;  // NDC
layout(location = 1) in vec4 a_colour;    // straight alpha
out vec4 v_colour;
void main() { v_colour = a_colour; gl_Position = vec4(a_position, 1.0); }
)";
constexpr const char* kSolidFs = R"(#version 330 core
in vec4 v_colour;
out vec4 o_colour;
void main() { o_colour = vec4(v_colour.rgb * v_colour.a, v_colour.a); }
)";

// thick anti-aliased lines built as triangle strips in pixel space on the CPU
constexpr const char* kLineVs = R"(#version 330 core
layout(location = 0) in vec3 a_position;  // NDC
layout(location = 1) in vec4 a_colour;
layout(location = 2) in vec4 a_line;      // across (px), along (px), half width (px), dashed
out vec4 v_colour;
out vec4 v_line;
void main() { v_colour = a_colour; v_line = a_line; gl_Position = vec4(a_position, 1.0); }
)";
constexpr const char* kLineFs = R"(#version 330 core
uniform vec2 u_dash;  // on, off lengths (px)
in vec4 v_colour;
in vec4 v_line;
out vec4 o_colour;
void main() {
  float a = clamp(v_line.z + 0.5 - abs(v_line.x), 0.0, 1.0);
  if (v_line.w > 0.5) {
    float m = mod(v_line.y, u_dash.x + u_dash.y);
    a *= clamp(m + 0.5, 0.0, 1.0) * clamp(u_dash.x - m + 0.5, 0.0, 1.0);
  }
  a *= v_colour.a;
  o_colour = vec4(v_colour.rgb * a, a);
}
)";

// discs in pixel space: robots (2D) and legend marks
constexpr const char* kDiscVs = R"(#version 330 core
layout(location = 0) in vec3 a_position;  // NDC
layout(location = 1) in vec4 a_colour;
layout(location = 2) in vec3 a_disc;      // offset from the centre (px), radius (px)
out vec4 v_colour;
out vec3 v_disc;
void main() { v_colour = a_colour; v_disc = a_disc; gl_Position = vec4(a_position, 1.0); }
)";
constexpr const char* kDiscFs = R"(#version 330 core
uniform vec4 u_edge;  // straight alpha; mixed in over the outermost ~1.2 px of larger discs
in vec4 v_colour;
in vec3 v_disc;
out vec4 o_colour;
void main() {
  float r = length(v_disc.xy);
  float radius = v_disc.z;
  float a = clamp(radius - r + 0.5, 0.0, 1.0) * v_colour.a;
  vec3 rgb = v_colour.rgb;
  if (radius >= 4.0) rgb = mix(rgb, u_edge.rgb, clamp(r - radius + 1.7, 0.0, 1.0) * u_edge.a);
  o_colour = vec4(rgb * a, a);
}
)";

// bitmap text: one quad per glyph, aligned to whole pixels, texel-exact lookups
constexpr const char* kTextVs = R"(#version 330 core
layout(location = 0) in vec2 a_position;  // NDC
layout(location = 1) in vec2 a_texel;     // glyph atlas texel coordinates
out vec2 v_texel;
void main() { v_texel = a_texel; gl_Position = vec4(a_position, 0.0, 1.0); }
)";
constexpr const char* kTextFs = R"(#version 330 core
uniform sampler2D u_font;
uniform vec4 u_colour;
in vec2 v_texel;
out vec4 o_colour;
void main() {
  float on = texelFetch(u_font, ivec2(floor(v_texel)), 0).r;
  float a = (on > 0.5 ? 1.0 : 0.0) * u_colour.a;
  o_colour = vec4(u_colour.rgb * a, a);
}
)";

// the 2D region: every pixel evaluates every row (see the header of region.h for f_l)
constexpr const char* kRegionVs = R"(#version 330 core
uniform vec4 u_rect;  // NDC x0, y0, x1, y1: the region's screen box, or the viewport
void main() {
  // two triangles covering the rectangle
  const int kCorner[6] = int[6](0, 1, 2, 0, 2, 3);  // (x0 y0) (x1 y0) (x1 y1) (x0 y1)
  int corner = kCorner[gl_VertexID];
  vec2 p = vec2(corner == 1 || corner == 2 ? u_rect.z : u_rect.x, corner >= 2 ? u_rect.w : u_rect.y);
  gl_Position = vec4(p, 0.0, 1.0);
}
)";
constexpr const char* kRegionFs = R"(#version 330 core
const int kMaxRows = 16;
uniform int u_dim;
uniform int u_row_count;
uniform int u_shape[kMaxRows];  // 0 superellipsoid, 1 half-space
uniform vec3 u_centre[kMaxRows];
uniform vec3 u_axes[kMaxRows];
uniform float u_exponent[kMaxRows];
uniform int u_outside[kMaxRows];
uniform vec3 u_normal[kMaxRows];
uniform float u_offset[kMaxRows];
uniform mat3 u_A;            // T = A (x - origin)
uniform vec3 u_view_offset;  // camera centre - origin (world, m)
uniform float u_mpp;         // m per px
uniform vec2 u_size;         // viewport, px
uniform vec4 u_fill;         // straight alpha
uniform vec4 u_outline;
uniform float u_outline_half_width;  // px
out vec4 o_colour;
void main() {
  vec2 d = (gl_FragCoord.xy - 0.5 * u_size) * u_mpp;
  vec3 T = u_A * (u_view_offset + vec3(d, 0.0));
  mat3 At = transpose(u_A);
  // signed distance in px, estimated row by row as f / |grad_px f|; the max over rows has
  // the sign of max f, so "inside" is exactly "every row <= 0"
  float dist = -1e30;
  for (int l = 0; l < u_row_count; ++l) {
    vec3 y = T - u_centre[l];
    float f;
    vec3 g;
    if (u_shape[l] == 1) {
      vec3 n = u_normal[l];
      if (u_dim == 2) { n.z = 0.0; y.z = 0.0; }
      f = dot(n, y) - u_offset[l];
      g = n;
    } else {
      vec3 z = y / u_axes[l];
      if (u_dim == 2) z.z = 0.0;
      vec3 az = abs(z);
      float m = max(max(az.x, az.y), az.z);
      float rho = 0.0;
      g = vec3(0.0);
      if (m > 0.0) {
        float p = u_exponent[l];
        vec3 w = az / m;  // scaled as in core/region.cpp: no overflow for large p
        rho = m * pow(pow(w.x, p) + pow(w.y, p) + pow(w.z, p), 1.0 / p);
        g = sign(z) * pow(az / rho, vec3(p - 1.0)) / u_axes[l];
      }
      f = rho - 1.0;
      if (u_outside[l] != 0) { f = -f; g = -g; }
    }
    vec3 g_px = At * g * u_mpp;
    dist = max(dist, f / max(length(g_px.xy), 1e-20));
  }
  float fill_a = clamp(0.5 - dist, 0.0, 1.0) * u_fill.a;
  float line_a = clamp(u_outline_half_width + 0.5 - abs(dist), 0.0, 1.0) * u_outline.a;
  o_colour = vec4(u_outline.rgb * line_a, line_a) +
             vec4(u_fill.rgb * fill_a, fill_a) * (1.0 - line_a);
}
)";

// lit meshes (3D): robots' spheres and the region's surface
constexpr const char* kMeshVs = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
uniform mat4 u_model;
uniform mat3 u_normal_matrix;
uniform mat4 u_view_proj;
uniform vec4 u_colour;  // straight alpha
out vec3 v_world;
out vec3 v_normal;
out vec4 v_colour;
void main() {
  vec4 w = u_model * vec4(a_position, 1.0);
  v_world = w.xyz;
  v_normal = u_normal_matrix * a_normal;
  v_colour = u_colour;
  gl_Position = u_view_proj * w;
}
)";
// robots: ray-cast sphere impostors, one camera-facing quad each. The fragment shader
// intersects its view ray with the sphere, shades the hit and writes its true depth; the
// silhouette is anti-aliased from the ray's miss distance, so spheres need no dense mesh
// (llvmpipe pays for every tiny triangle)
constexpr const char* kSphereVs = R"(#version 330 core
layout(location = 0) in vec4 a_sphere;  // centre (world), radius
layout(location = 1) in vec4 a_colour;  // straight alpha
layout(location = 2) in vec2 a_corner;  // (+-1, +-1)
uniform mat4 u_view;
uniform mat4 u_proj;
out vec3 v_centre;  // view space
out float v_radius;
out vec3 v_point;   // view space, on the quad
out vec4 v_colour;
void main() {
  vec3 c = (u_view * vec4(a_sphere.xyz, 1.0)).xyz;
  float r = a_sphere.w;
  float d = max(length(c), 1.001 * r);
  vec3 towards = -c / d;
  vec3 up = abs(towards.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
  vec3 ex = normalize(cross(up, towards));
  vec3 ey = cross(towards, ex);
  // the quad sits on the sphere's near side and holds its silhouette cone, with a margin
  float half_size = 1.15 * (d - r) * r / sqrt(d * d - r * r);
  v_point = c + towards * r + (a_corner.x * ex + a_corner.y * ey) * half_size;
  v_centre = c;
  v_radius = r;
  v_colour = a_colour;
  gl_Position = u_proj * vec4(v_point, 1.0);
}
)";
constexpr const char* kSphereFs = R"(#version 330 core
uniform mat4 u_proj;
uniform mat3 u_view_to_world;
uniform vec3 u_light;  // view space, unit
in vec3 v_centre;
in float v_radius;
in vec3 v_point;
in vec4 v_colour;
out vec4 o_colour;
void main() {
  vec3 dir = normalize(v_point);
  float b = dot(dir, v_centre);
  float miss2 = max(dot(v_centre, v_centre) - b * b, 0.0);
  float miss = sqrt(miss2);  // distance of the ray from the centre
  float coverage = clamp((v_radius - miss) / max(fwidth(miss), 1e-7) + 0.5, 0.0, 1.0);
  if (coverage <= 0.0) discard;
  vec3 p = dir * (b - sqrt(max(v_radius * v_radius - miss2, 0.0)));
  vec3 n = normalize(p - v_centre);
  float diffuse = max(dot(n, u_light), 0.0);
  float sky = 0.5 + 0.5 * (u_view_to_world * n).z;
  float spec = 0.35 * pow(max(dot(n, normalize(u_light - dir)), 0.0), 48.0);
  vec3 rgb = min(v_colour.rgb * (0.30 + 0.15 * sky + 0.60 * diffuse) + vec3(spec), vec3(1.0));
  vec4 clip = u_proj * vec4(p, 1.0);
  gl_FragDepth = 0.5 * clip.z / clip.w + 0.5;
  float a = coverage * v_colour.a;
  o_colour = vec4(rgb * a, a);
}
)";
constexpr const char* kMeshFs = R"(#version 330 core
uniform vec3 u_eye;
uniform vec3 u_light;   // unit, towards the light
uniform float u_specular;
uniform float u_fresnel;  // extra opacity at grazing angles: the surface's silhouette
in vec3 v_world;
in vec3 v_normal;
in vec4 v_colour;  // straight alpha
out vec4 o_colour;
void main() {
  vec3 n = normalize(v_normal);
  if (!gl_FrontFacing) n = -n;
  vec3 v = normalize(u_eye - v_world);
  float diffuse = max(dot(n, u_light), 0.0);
  float sky = 0.5 + 0.5 * n.z;
  float spec = u_specular * pow(max(dot(n, normalize(u_light + v)), 0.0), 48.0);
  vec3 rgb = v_colour.rgb * (0.30 + 0.15 * sky + 0.60 * diffuse) + vec3(spec);
  float a = clamp(v_colour.a + u_fresnel * pow(1.0 - abs(dot(n, v)), 3.0), 0.0, 1.0);
  o_colour = vec4(min(rgb, vec3(1.0)) * a, a);
}
)";

// the ground (3D): a plane with an anti-aliased grid, fading out at its border, and soft
// shadow decals
constexpr const char* kGroundVs = R"(#version 330 core
layout(location = 0) in vec3 a_position;  // world
layout(location = 1) in vec3 a_decal;     // shadow: offset / radius (xy), strength (z)
uniform mat4 u_view_proj;
out vec3 v_world;
out vec3 v_decal;
void main() { v_world = a_position; v_decal = a_decal; gl_Position = u_view_proj * vec4(a_position, 1.0); }
)";
constexpr const char* kGroundFs = R"(#version 330 core
uniform int u_mode;  // 0 ground, 1 shadow decal
uniform float u_spacing;
uniform vec2 u_centre;
uniform vec2 u_half;
uniform vec4 u_base;
uniform vec4 u_minor;
uniform vec4 u_major;
in vec3 v_world;
in vec3 v_decal;
out vec4 o_colour;
float GridLine(vec2 g, float half_width) {
  vec2 fw = max(fwidth(g), vec2(1e-6));
  vec2 d = abs(fract(g - 0.5) - 0.5) / fw;
  // fade out where cells get a few px small (no moire near the horizon)
  float fade = 1.0 - smoothstep(0.12, 0.35, max(fw.x, fw.y));
  return (1.0 - clamp(min(d.x, d.y) - half_width, 0.0, 1.0)) * fade;
}
void main() {
  if (u_mode == 1) {
    float r = length(v_decal.xy);
    float a = v_decal.z * (1.0 - smoothstep(0.35, 1.0, r));
    o_colour = vec4(0.0, 0.0, 0.0, a);
    return;
  }
  vec2 g = v_world.xy / u_spacing;
  vec3 rgb = u_base.rgb;
  rgb = mix(rgb, u_minor.rgb, u_minor.a * GridLine(g, 0.25));
  rgb = mix(rgb, u_major.rgb, u_major.a * GridLine(g / 5.0, 0.5));
  vec2 q = abs(v_world.xy - u_centre) / u_half;
  float a = 1.0 - smoothstep(0.6, 1.0, max(q.x, q.y));
  o_colour = vec4(rgb * a, a);
}
)";

// ---------------------------------------------------------------------------------------------
// small GL helpers

GLuint Compile(const Gl& gl, GLenum type, const char* source, const char* name) {
  const GLuint shader = gl.CreateShader(type);
  gl.ShaderSource(shader, 1, &source, nullptr);
  gl.CompileShader(shader);
  GLint ok = 0;
  gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    gl.GetShaderInfoLog(shader, sizeof log, nullptr, log);
    gl.DeleteShader(shader);
    throw std::runtime_error(std::string("renderer: shader '") + name +
                             "' does not compile: " + log);
  }
  return shader;
}

GLuint Link(const Gl& gl, const char* vs, const char* fs, const char* name) {
  const GLuint v = Compile(gl, GL_VERTEX_SHADER, vs, name);
  const GLuint f = Compile(gl, GL_FRAGMENT_SHADER, fs, name);
  const GLuint program = gl.CreateProgram();
  gl.AttachShader(program, v);
  gl.AttachShader(program, f);
  gl.LinkProgram(program);
  gl.DeleteShader(v);
  gl.DeleteShader(f);
  GLint ok = 0;
  gl.GetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    gl.GetProgramInfoLog(program, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("renderer: program '") + name + "' does not link: " + log);
  }
  return program;
}

/// A vertex array streamed from the CPU every frame: float attributes at locations 0, 1, ...
struct Stream {
  GLuint vao = 0, vbo = 0;
  int floats_per_vertex = 0;
};

Stream MakeStream(const Gl& gl, std::initializer_list<int> sizes) {
  Stream s;
  for (int size : sizes) s.floats_per_vertex += size;
  gl.GenVertexArrays(1, &s.vao);
  gl.GenBuffers(1, &s.vbo);
  gl.BindVertexArray(s.vao);
  gl.BindBuffer(GL_ARRAY_BUFFER, s.vbo);
  int location = 0, offset = 0;
  for (int size : sizes) {
    gl.EnableVertexAttribArray(location);
    gl.VertexAttribPointer(location, size, GL_FLOAT, GL_FALSE, s.floats_per_vertex * sizeof(float),
                           reinterpret_cast<const void*>(offset * sizeof(float)));
    ++location;
    offset += size;
  }
  gl.BindVertexArray(0);
  return s;
}

void DrawStream(const Gl& gl, const Stream& s, const std::vector<float>& data,
                GLenum mode = GL_TRIANGLES) {
  if (data.empty()) return;
  gl.BindVertexArray(s.vao);
  gl.BindBuffer(GL_ARRAY_BUFFER, s.vbo);
  gl.BufferData(GL_ARRAY_BUFFER, data.size() * sizeof(float), data.data(), GL_STREAM_DRAW);
  gl.DrawArrays(mode, 0, static_cast<GLsizei>(data.size() / s.floats_per_vertex));
  gl.BindVertexArray(0);
}

/// A static mesh on the GPU: positions and normals (locations 0, 1), optional indices.
struct GpuMesh {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLsizei count = 0;  // indices, or vertices when not indexed
  bool indexed = false;
};

void Upload(const Gl& gl, const RenderMesh& mesh, GpuMesh& out) {
  if (out.vao == 0) {
    gl.GenVertexArrays(1, &out.vao);
    gl.GenBuffers(1, &out.vbo);
    gl.GenBuffers(1, &out.ibo);
  }
  std::vector<float> data;
  data.reserve(mesh.positions.size() * 6);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    data.insert(data.end(), mesh.positions[i].data(), mesh.positions[i].data() + 3);
    data.insert(data.end(), mesh.normals[i].data(), mesh.normals[i].data() + 3);
  }
  gl.BindVertexArray(out.vao);
  gl.BindBuffer(GL_ARRAY_BUFFER, out.vbo);
  gl.BufferData(GL_ARRAY_BUFFER, data.size() * sizeof(float), data.data(), GL_STATIC_DRAW);
  gl.EnableVertexAttribArray(0);
  gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  gl.EnableVertexAttribArray(1);
  gl.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                         reinterpret_cast<const void*>(3 * sizeof(float)));
  out.indexed = !mesh.indices.empty();
  if (out.indexed) {
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, out.ibo);
    gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, mesh.indices.size() * sizeof(uint32_t),
                  mesh.indices.data(), GL_STATIC_DRAW);
    out.count = static_cast<GLsizei>(mesh.indices.size());
  } else {
    out.count = static_cast<GLsizei>(mesh.positions.size());
  }
  gl.BindVertexArray(0);
}

void DrawMesh(const Gl& gl, const GpuMesh& mesh) {
  if (mesh.count == 0) return;
  gl.BindVertexArray(mesh.vao);
  if (mesh.indexed)
    gl.DrawElements(GL_TRIANGLES, mesh.count, GL_UNSIGNED_INT, nullptr);
  else
    gl.DrawArrays(GL_TRIANGLES, 0, mesh.count);
  gl.BindVertexArray(0);
}

bool SameRegion(const Region& a, const Region& b) {
  if (a.dim != b.dim || a.rows.size() != b.rows.size()) return false;
  for (size_t l = 0; l < a.rows.size(); ++l) {
    const RegionRow &p = a.rows[l], &q = b.rows[l];
    if (p.shape != q.shape || p.centre != q.centre || p.semi_axes != q.semi_axes ||
        p.exponent != q.exponent || p.outside != q.outside || p.normal != q.normal ||
        p.offset != q.offset)
      return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// geometry in pixel space

/// Pixel -> NDC for one image size.
struct PixelSpace {
  double width, height;
  float X(double px) const { return static_cast<float>(2.0 * px / width - 1.0); }
  float Y(double py) const { return static_cast<float>(1.0 - 2.0 * py / height); }
};

void PushColour(std::vector<float>& out, const Rgba& c, float alpha_scale = 1.0f) {
  out.insert(out.end(), {c.r, c.g, c.b, c.a * alpha_scale});
}

/// A filled axis-aligned rectangle, px.
void AddRect(std::vector<float>& out, const PixelSpace& ps, double x0, double y0, double x1,
             double y1, const Rgba& c) {
  const float xs[6] = {ps.X(x0), ps.X(x1), ps.X(x1), ps.X(x0), ps.X(x1), ps.X(x0)};
  const float ys[6] = {ps.Y(y0), ps.Y(y0), ps.Y(y1), ps.Y(y0), ps.Y(y1), ps.Y(y1)};
  for (int i = 0; i < 6; ++i) {
    out.insert(out.end(), {xs[i], ys[i], 0.0f});
    PushColour(out, c);
  }
}

/// A panel: a translucent white box with a 1 px frame, px.
void AddPanel(std::vector<float>& out, const PixelSpace& ps, double x0, double y0, double x1,
              double y1) {
  AddRect(out, ps, x0, y0, x1, y1, palette::kPanel);
  AddRect(out, ps, x0, y0, x1, y0 + 1, palette::kPanelEdge);
  AddRect(out, ps, x0, y1 - 1, x1, y1, palette::kPanelEdge);
  AddRect(out, ps, x0, y0 + 1, x0 + 1, y1 - 1, palette::kPanelEdge);
  AddRect(out, ps, x1 - 1, y0 + 1, x1, y1 - 1, palette::kPanelEdge);
}

/// A disc of radius r px centred at (x, y) px.
void AddDisc(std::vector<float>& out, const PixelSpace& ps, double x, double y, double r,
             const Rgba& c) {
  const double e = r + 1.5;
  const double dx[6] = {-e, e, e, -e, e, -e};
  const double dy[6] = {-e, -e, e, -e, e, e};
  for (int i = 0; i < 6; ++i) {
    out.insert(out.end(), {ps.X(x + dx[i]), ps.Y(y + dy[i]), 0.0f});
    PushColour(out, c);
    out.insert(out.end(),
               {static_cast<float>(dx[i]), static_cast<float>(dy[i]), static_cast<float>(r)});
  }
}

/// One vertex of a polyline: pixel position, NDC depth, opacity factor.
struct LinePoint {
  double x, y, z;
  float alpha;
};

/// A polyline `half_width` px wide with mitred joins, as triangles (one draw for many lines).
void AddPolyline(std::vector<float>& out, const PixelSpace& ps, std::vector<LinePoint> points,
                 const Rgba& c, double half_width, bool dashed) {
  // drop points closer than 1.5 px to the previous one: a robot standing still, or a trail
  // sampled finer than the screen shows
  std::vector<LinePoint> kept;
  kept.reserve(points.size());
  for (const LinePoint& p : points) {
    if (!kept.empty() && std::hypot(p.x - kept.back().x, p.y - kept.back().y) < 1.5) {
      if (&p == &points.back() && kept.size() > 1) kept.back() = p;
      continue;
    }
    kept.push_back(p);
  }
  const size_t n = kept.size();
  if (n < 2) return;
  const double reach = half_width + 1.0;  // the anti-aliased fringe
  std::vector<Eigen::Vector2d> offset(n);
  auto normal_of = [&](size_t a, size_t b) {
    const Eigen::Vector2d d(kept[b].x - kept[a].x, kept[b].y - kept[a].y);
    return Eigen::Vector2d(-d.y(), d.x()).normalized();
  };
  for (size_t i = 0; i < n; ++i) {
    if (i == 0) {
      offset[i] = normal_of(0, 1) * reach;
    } else if (i == n - 1) {
      offset[i] = normal_of(n - 2, n - 1) * reach;
    } else {
      const Eigen::Vector2d n0 = normal_of(i - 1, i), n1 = normal_of(i, i + 1);
      Eigen::Vector2d m = n0 + n1;
      if (m.norm() < 1e-6) m = n1;  // a full turn back
      m.normalize();
      offset[i] = m * (reach / std::max(m.dot(n1), 0.5));  // miter, limited to 2x
    }
  }
  std::vector<double> along(n, 0.0);
  for (size_t i = 1; i < n; ++i)
    along[i] = along[i - 1] + std::hypot(kept[i].x - kept[i - 1].x, kept[i].y - kept[i - 1].y);
  auto vertex = [&](size_t i, double side) {
    const LinePoint& p = kept[i];
    out.insert(out.end(), {ps.X(p.x + side * offset[i].x()), ps.Y(p.y + side * offset[i].y()),
                           static_cast<float>(p.z)});
    PushColour(out, c, p.alpha);
    out.insert(out.end(), {static_cast<float>(side * reach), static_cast<float>(along[i]),
                           static_cast<float>(half_width), dashed ? 1.0f : 0.0f});
  };
  for (size_t i = 0; i + 1 < n; ++i) {
    vertex(i, 1.0);
    vertex(i, -1.0);
    vertex(i + 1, 1.0);
    vertex(i, -1.0);
    vertex(i + 1, -1.0);
    vertex(i + 1, 1.0);
  }
}

/// Text at (x, y) px (top-left of the first glyph), integer scale.
void AddText(std::vector<float>& out, const PixelSpace& ps, const std::string& text, int x, int y,
             int scale) {
  int cx = x, cy = y;
  for (char c : text) {
    if (c == '\n') {
      cx = x;
      cy += kGlyphLineHeight * scale;
      continue;
    }
    if (c < kFirstGlyph || c > kLastGlyph) c = '?';
    if (c != ' ') {
      const float u0 = static_cast<float>((c - kFirstGlyph) * kGlyphAdvance);
      const float u1 = u0 + kGlyphWidth;
      const double x0 = cx, x1 = cx + kGlyphWidth * scale;
      const double y0 = cy, y1 = cy + kGlyphHeight * scale;
      const float v0 = 0.0f, v1 = static_cast<float>(kGlyphHeight);
      out.insert(out.end(), {ps.X(x0), ps.Y(y0), u0, v0, ps.X(x1), ps.Y(y0), u1, v0,
                             ps.X(x1), ps.Y(y1), u1, v1, ps.X(x0), ps.Y(y0), u0, v0,
                             ps.X(x1), ps.Y(y1), u1, v1, ps.X(x0), ps.Y(y1), u0, v1});
    }
    cx += kGlyphAdvance * scale;
  }
}

Eigen::Matrix4f ToFloat(const Mat4& m) { return m.cast<float>(); }

}  // namespace

// ---------------------------------------------------------------------------------------------

struct OffscreenRenderer::Impl {
  int width = 0, height = 0;
  OSMesaContext context = nullptr;
  std::vector<uint8_t> osmesa_buffer;  // the default framebuffer; we draw into our own
  Gl gl;
  std::string info;
  int samples = 0;
  GLuint ms_fbo = 0, ms_colour = 0, ms_depth = 0, resolve_fbo = 0, resolve_colour = 0;
  GLuint solid_program = 0, line_program = 0, disc_program = 0, text_program = 0;
  GLuint region_program = 0, mesh_program = 0, sphere_program = 0, ground_program = 0;
  Stream solid_stream, line_stream, disc_stream, text_stream, ground_stream, sphere_stream;
  GLuint empty_vao = 0, font_texture = 0;
  GpuMesh region_mesh, obstacle_mesh;
  bool region_cached = false;
  Region cached_region;
  WorldBox cached_t_box;
  std::vector<uint8_t> readback;

  ~Impl() {
    if (context == nullptr) return;
    if (OSMesaGetCurrentContext() == context) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    OSMesaDestroyContext(context);  // frees every GL object with it
  }

  void MakeCurrent() {
    if (!OSMesaMakeCurrent(context, osmesa_buffer.data(), GL_UNSIGNED_BYTE, width, height))
      throw std::runtime_error("OSMesa: OSMesaMakeCurrent failed");
  }

  GLint Uniform(GLuint program, const char* name) const {
    return gl.GetUniformLocation(program, name);
  }

  void Setup();
  void CreateFramebuffers();
  void CreateFont();
  void Draw(const FrameDescription& frame);
  void DrawRegion2D(const FrameDescription& frame);
  void DrawScene2D(const FrameDescription& frame);
  void DrawScene3D(const FrameDescription& frame);
  void DrawRegion3D(const FrameDescription& frame, const Mat4& view_proj, const Vec3& light);
  void DrawObstacles2D(const FrameDescription& frame);
  void DrawObstacles3D(const FrameDescription& frame, const Mat4& view_proj, const Vec3& light);
  /// Binds the lit-mesh program with a model transform, its normal matrix, the camera and the
  /// light (the uniforms every lit surface shares).
  void UseMeshProgram(const FrameDescription& frame, const Eigen::Matrix4f& model,
                      const Eigen::Matrix3f& normal_matrix, const Mat4& view_proj,
                      const Vec3& light);
  void DrawOverlay(const FrameDescription& frame);
  void DrawLines(const std::vector<float>& vertices, int scale);
};

void OffscreenRenderer::Impl::Setup() {
  // a 3.3 core context, no buffers of its own beyond the colour we never draw into
  const int attributes[] = {OSMESA_FORMAT,
                            OSMESA_RGBA,
                            OSMESA_DEPTH_BITS,
                            0,
                            OSMESA_STENCIL_BITS,
                            0,
                            OSMESA_ACCUM_BITS,
                            0,
                            OSMESA_PROFILE,
                            OSMESA_CORE_PROFILE,
                            OSMESA_CONTEXT_MAJOR_VERSION,
                            3,
                            OSMESA_CONTEXT_MINOR_VERSION,
                            3,
                            0};
  context = OSMesaCreateContextAttribs(attributes, nullptr);
  if (context == nullptr)
    throw std::runtime_error(
        "OSMesa: could not create an OpenGL 3.3 core context (is Mesa's libOSMesa with the "
        "llvmpipe driver installed? Debian: libosmesa6)");
  osmesa_buffer.assign(static_cast<size_t>(width) * height * 4, 0);
  MakeCurrent();
  LoadGl(gl);
  const auto text = [&](GLenum name) {
    const GLubyte* s = gl.GetString(name);
    return s != nullptr ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
  };
  info = text(GL_VERSION) + ", " + text(GL_RENDERER);

  GLint max_size = 0;
  gl.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  if (width > max_size || height > max_size)
    throw std::invalid_argument("renderer: " + std::to_string(width) + " x " +
                                std::to_string(height) + " exceeds the largest image (" +
                                std::to_string(max_size) + " px a side) of " + info);
  CreateFramebuffers();

  solid_program = Link(gl, kSolidVs, kSolidFs, "solid");
  line_program = Link(gl, kLineVs, kLineFs, "line");
  disc_program = Link(gl, kDiscVs, kDiscFs, "disc");
  text_program = Link(gl, kTextVs, kTextFs, "text");
  region_program = Link(gl, kRegionVs, kRegionFs, "region");
  mesh_program = Link(gl, kMeshVs, kMeshFs, "mesh");
  sphere_program = Link(gl, kSphereVs, kSphereFs, "sphere");
  ground_program = Link(gl, kGroundVs, kGroundFs, "ground");
  solid_stream = MakeStream(gl, {3, 4});
  line_stream = MakeStream(gl, {3, 4, 4});
  disc_stream = MakeStream(gl, {3, 4, 3});
  text_stream = MakeStream(gl, {2, 2});
  sphere_stream = MakeStream(gl, {4, 4, 2});
  ground_stream = MakeStream(gl, {3, 3});
  gl.GenVertexArrays(1, &empty_vao);
  CreateFont();
  const GLenum error = gl.GetError();
  if (error != GL_NO_ERROR)
    throw std::runtime_error("renderer: OpenGL error " + std::to_string(error) + " in set-up");
}

void OffscreenRenderer::Impl::CreateFramebuffers() {
  GLint max_samples = 0;
  gl.GetIntegerv(GL_MAX_SAMPLES, &max_samples);
  samples = std::min(4, static_cast<int>(max_samples));
  if (samples < 2) samples = 0;

  gl.GenRenderbuffers(1, &ms_colour);
  gl.BindRenderbuffer(GL_RENDERBUFFER, ms_colour);
  gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, width, height);
  gl.GenRenderbuffers(1, &ms_depth);
  gl.BindRenderbuffer(GL_RENDERBUFFER, ms_depth);
  gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, width, height);
  gl.GenFramebuffers(1, &ms_fbo);
  gl.BindFramebuffer(GL_FRAMEBUFFER, ms_fbo);
  gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, ms_colour);
  gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, ms_depth);
  if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("renderer: the multisampled framebuffer is incomplete on " + info);

  gl.GenRenderbuffers(1, &resolve_colour);
  gl.BindRenderbuffer(GL_RENDERBUFFER, resolve_colour);
  gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, 0, GL_RGBA8, width, height);
  gl.GenFramebuffers(1, &resolve_fbo);
  gl.BindFramebuffer(GL_FRAMEBUFFER, resolve_fbo);
  gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, resolve_colour);
  if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("renderer: the resolve framebuffer is incomplete on " + info);
}

void OffscreenRenderer::Impl::CreateFont() {
  // the atlas: glyph g at columns [6 g, 6 g + 5), rows top first
  const int atlas_width = kGlyphCount * kGlyphAdvance;
  std::vector<uint8_t> atlas(static_cast<size_t>(atlas_width) * kGlyphHeight, 0);
  for (int g = 0; g < kGlyphCount; ++g)
    for (int row = 0; row < kGlyphHeight; ++row) {
      const uint8_t bits = GlyphRow(static_cast<char>(kFirstGlyph + g), row);
      for (int col = 0; col < kGlyphWidth; ++col)
        if (bits & (1 << (kGlyphWidth - 1 - col)))
          atlas[static_cast<size_t>(row) * atlas_width + g * kGlyphAdvance + col] = 255;
    }
  gl.GenTextures(1, &font_texture);
  gl.BindTexture(GL_TEXTURE_2D, font_texture);
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  gl.TexImage2D(GL_TEXTURE_2D, 0, GL_R8, atlas_width, kGlyphHeight, 0, GL_RED, GL_UNSIGNED_BYTE,
                atlas.data());
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
}

void OffscreenRenderer::Impl::DrawLines(const std::vector<float>& vertices, int scale) {
  gl.UseProgram(line_program);
  gl.Uniform2f(Uniform(line_program, "u_dash"), 7.0f * scale, 5.0f * scale);
  DrawStream(gl, line_stream, vertices);
}

void OffscreenRenderer::Impl::DrawRegion2D(const FrameDescription& frame) {
  const Region& region = frame.region;
  if (region.rows.empty()) return;
  const int count = static_cast<int>(region.rows.size());
  int shape[kMaxRenderRows] = {}, outside[kMaxRenderRows] = {};
  float centre[3 * kMaxRenderRows] = {}, axes[3 * kMaxRenderRows] = {};
  float normal[3 * kMaxRenderRows] = {}, exponent[kMaxRenderRows] = {};
  float offset[kMaxRenderRows] = {};
  for (int l = 0; l < count; ++l) {
    const RegionRow& row = region.rows[l];
    shape[l] = row.shape == RowShape::kHalfSpace ? 1 : 0;
    outside[l] = row.outside ? 1 : 0;
    exponent[l] = static_cast<float>(row.exponent);
    offset[l] = static_cast<float>(row.offset);
    for (int k = 0; k < 3; ++k) {
      centre[3 * l + k] = static_cast<float>(row.centre[k]);
      axes[3 * l + k] = static_cast<float>(row.semi_axes[k]);
      normal[3 * l + k] = static_cast<float>(row.normal[k]);
    }
  }
  const GLuint p = region_program;
  gl.UseProgram(p);
  gl.Uniform1i(Uniform(p, "u_dim"), region.dim);
  gl.Uniform1i(Uniform(p, "u_row_count"), count);
  gl.Uniform1iv(Uniform(p, "u_shape"), count, shape);
  gl.Uniform1iv(Uniform(p, "u_outside"), count, outside);
  gl.Uniform3fv(Uniform(p, "u_centre"), count, centre);
  gl.Uniform3fv(Uniform(p, "u_axes"), count, axes);
  gl.Uniform3fv(Uniform(p, "u_normal"), count, normal);
  gl.Uniform1fv(Uniform(p, "u_exponent"), count, exponent);
  gl.Uniform1fv(Uniform(p, "u_offset"), count, offset);
  const Eigen::Matrix3f A = frame.region_frame.A.cast<float>();
  gl.UniformMatrix3fv(Uniform(p, "u_A"), 1, GL_FALSE, A.data());
  // the offset of the view from the region's origin, in double before the cast: the shader
  // then only adds pixel-sized offsets to it
  const Vec3 view_offset = frame.camera.centre - frame.region_frame.origin;
  gl.Uniform3f(Uniform(p, "u_view_offset"), static_cast<float>(view_offset.x()),
               static_cast<float>(view_offset.y()), 0.0f);
  gl.Uniform1f(Uniform(p, "u_mpp"), static_cast<float>(frame.camera.metres_per_pixel));
  gl.Uniform2f(Uniform(p, "u_size"), static_cast<float>(width), static_cast<float>(height));
  const Rgba& fill = palette::kRegionFill;
  const Rgba& line = palette::kRegionOutline;
  gl.Uniform4f(Uniform(p, "u_fill"), fill.r, fill.g, fill.b, fill.a);
  gl.Uniform4f(Uniform(p, "u_outline"), line.r, line.g, line.b, line.a);
  const int scale = TextScale(width, height);
  gl.Uniform1f(Uniform(p, "u_outline_half_width"), 0.75f + 0.25f * (scale - 1));
  // shade only the region's box on screen (plus the outline), when the rows bound it
  double x0 = 0.0, y0 = 0.0, x1 = width, y1 = height;
  const WorldBox box = RegionWorldBox(region, frame.region_frame);
  if (!box.Empty()) {
    const Mat4 to_clip = WorldToClip(frame.camera, width, height);
    const PixelPoint lo = WorldToPixel(to_clip, width, height, box.min);
    const PixelPoint hi = WorldToPixel(to_clip, width, height, box.max);
    const double grow = 3.0 * scale + 2.0;
    x0 = std::clamp(std::min(lo.x, hi.x) - grow, 0.0, static_cast<double>(width));
    x1 = std::clamp(std::max(lo.x, hi.x) + grow, 0.0, static_cast<double>(width));
    y0 = std::clamp(std::min(lo.y, hi.y) - grow, 0.0, static_cast<double>(height));
    y1 = std::clamp(std::max(lo.y, hi.y) + grow, 0.0, static_cast<double>(height));
    if (x1 <= x0 || y1 <= y0) return;  // off screen
  }
  const PixelSpace ps{static_cast<double>(width), static_cast<double>(height)};
  gl.Uniform4f(Uniform(p, "u_rect"), ps.X(x0), ps.Y(y1), ps.X(x1), ps.Y(y0));
  gl.BindVertexArray(empty_vao);
  gl.DrawArrays(GL_TRIANGLES, 0, 6);
  gl.BindVertexArray(0);
}

void OffscreenRenderer::Impl::DrawScene2D(const FrameDescription& frame) {
  const PixelSpace ps{static_cast<double>(width), static_cast<double>(height)};
  const Camera& camera = frame.camera;
  const int scale = TextScale(width, height);
  const Mat4 to_clip = WorldToClip(camera, width, height);
  const auto to_line_points = [&](const std::vector<Vec3>& path, bool fade) {
    std::vector<LinePoint> points;
    points.reserve(path.size());
    const double n = static_cast<double>(path.size());
    for (size_t i = 0; i < path.size(); ++i) {
      const PixelPoint q = WorldToPixel(to_clip, width, height, path[i]);
      const float alpha = fade ? static_cast<float>((i + 1) / n) : 1.0f;
      points.push_back({q.x, q.y, 0.0, alpha});
    }
    return points;
  };

  DrawRegion2D(frame);
  DrawObstacles2D(frame);

  // the centre path (dashed) and the trails (fading: oldest transparent)
  std::vector<float> lines;
  AddPolyline(lines, ps, to_line_points(frame.centre_path, false), palette::kCentrePath,
              0.6 * scale, true);
  for (const std::vector<Vec3>& trail : frame.trails)
    AddPolyline(lines, ps, to_line_points(trail, true), palette::kTrail, 0.55 * scale, false);
  // the region's origin: a small cross at the head of its path
  if (!frame.region.rows.empty()) {
    const PixelPoint o = WorldToPixel(to_clip, width, height, frame.region_frame.origin);
    const double arm = 4.0 * scale;
    AddPolyline(lines, ps, {{o.x - arm, o.y, 0.0, 1.0f}, {o.x + arm, o.y, 0.0, 1.0f}},
                palette::kRegionOutline, 0.6 * scale, false);
    AddPolyline(lines, ps, {{o.x, o.y - arm, 0.0, 1.0f}, {o.x, o.y + arm, 0.0, 1.0f}},
                palette::kRegionOutline, 0.6 * scale, false);
  }
  DrawLines(lines, scale);

  // robots: true radius, at least 2 px; the ones in trouble drawn last, on top
  std::vector<float> discs;
  for (const FrameRobot::State state :
       {FrameRobot::State::kInside, FrameRobot::State::kOutside, FrameRobot::State::kTooClose})
    for (const FrameRobot& robot : frame.robots) {
      if (robot.state != state) continue;
      const PixelPoint q = WorldToPixel(to_clip, width, height, robot.position);
      const double r = std::max(robot.radius / camera.metres_per_pixel, 2.0);
      AddDisc(discs, ps, q.x, q.y, r, RobotColour(state));
    }
  gl.UseProgram(disc_program);
  const Rgba& edge = palette::kRobotEdge;
  gl.Uniform4f(Uniform(disc_program, "u_edge"), edge.r, edge.g, edge.b, edge.a);
  DrawStream(gl, disc_stream, discs);
}

void OffscreenRenderer::Impl::DrawObstacles2D(const FrameDescription& frame) {
  if (frame.obstacles.empty()) return;
  const PixelSpace ps{static_cast<double>(width), static_cast<double>(height)};
  const int scale = TextScale(width, height);
  const Mat4 to_clip = WorldToClip(frame.camera, width, height);
  // opaque fills (every 2D outline is convex: a fan), then a thin anti-aliased edge on top
  std::vector<float> fill, edges;
  for (const FrameObstacle& o : frame.obstacles) {
    const std::vector<Vec3> outline = ObstacleOutline2D(o);
    if (outline.size() < 3) continue;
    std::vector<LinePoint> points;
    for (const Vec3& x : outline) {
      const PixelPoint q = WorldToPixel(to_clip, width, height, x);
      points.push_back({q.x, q.y, 0.0, 1.0f});
    }
    for (size_t k = 1; k + 1 < points.size(); ++k)
      for (const size_t i : {size_t{0}, k, k + 1}) {
        fill.insert(fill.end(), {ps.X(points[i].x), ps.Y(points[i].y), 0.0f});
        PushColour(fill, palette::kObstacleFill);
      }
    points.push_back(points[0]);  // closed, overlapping the first segment for a clean joint
    points.push_back(points[1]);
    AddPolyline(edges, ps, points, palette::kObstacleEdge, 0.5 * scale, false);
  }
  gl.UseProgram(solid_program);
  DrawStream(gl, solid_stream, fill);
  DrawLines(edges, scale);
}

void OffscreenRenderer::Impl::UseMeshProgram(const FrameDescription& frame,
                                             const Eigen::Matrix4f& model,
                                             const Eigen::Matrix3f& normal_matrix,
                                             const Mat4& view_proj, const Vec3& light) {
  const Eigen::Matrix4f vp = ToFloat(view_proj);
  const GLuint p = mesh_program;
  gl.UseProgram(p);
  gl.UniformMatrix4fv(Uniform(p, "u_model"), 1, GL_FALSE, model.data());
  gl.UniformMatrix3fv(Uniform(p, "u_normal_matrix"), 1, GL_FALSE, normal_matrix.data());
  gl.UniformMatrix4fv(Uniform(p, "u_view_proj"), 1, GL_FALSE, vp.data());
  const Vec3& eye = frame.camera.eye;
  gl.Uniform3f(Uniform(p, "u_eye"), static_cast<float>(eye.x()), static_cast<float>(eye.y()),
               static_cast<float>(eye.z()));
  gl.Uniform3f(Uniform(p, "u_light"), static_cast<float>(light.x()), static_cast<float>(light.y()),
               static_cast<float>(light.z()));
}

void OffscreenRenderer::Impl::DrawObstacles3D(const FrameDescription& frame, const Mat4& view_proj,
                                              const Vec3& light) {
  if (frame.obstacles.empty()) return;
  RenderMesh surfaces;  // all obstacles at this frame's placement, world coordinates
  for (const FrameObstacle& o : frame.obstacles) {
    const RenderMesh one = ObstacleSurface(o);
    surfaces.positions.insert(surfaces.positions.end(), one.positions.begin(), one.positions.end());
    surfaces.normals.insert(surfaces.normals.end(), one.normals.begin(), one.normals.end());
  }
  if (surfaces.positions.empty()) return;
  Upload(gl, surfaces, obstacle_mesh);
  const Eigen::Matrix4f model = Eigen::Matrix4f::Identity();
  const Eigen::Matrix3f normal_matrix = Eigen::Matrix3f::Identity();
  const GLuint p = mesh_program;
  UseMeshProgram(frame, model, normal_matrix, view_proj, light);
  gl.Uniform1f(Uniform(p, "u_specular"), 0.10f);
  const Rgba& c = palette::kObstacleFill;
  gl.Uniform4f(Uniform(p, "u_colour"), c.r, c.g, c.b, 1.0f);
  gl.Uniform1f(Uniform(p, "u_fresnel"), 0.0f);
  DrawMesh(gl, obstacle_mesh);  // opaque, writing depth
}

void OffscreenRenderer::Impl::DrawRegion3D(const FrameDescription& frame, const Mat4& view_proj,
                                           const Vec3& light) {
  const Region& region = frame.region;
  if (region.rows.empty()) return;
  // mesh in T space, once per region; a region the rows do not bound is cut by the fitted
  // camera box mapped into T space
  WorldBox t_box = RegionTBox(region);
  if (t_box.Empty()) {
    const Camera& c = frame.camera;
    const Vec3 margin = 0.25 * (c.bounds_max - c.bounds_min);
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 x((corner & 1) ? c.bounds_max.x() + margin.x() : c.bounds_min.x() - margin.x(),
                   (corner & 2) ? c.bounds_max.y() + margin.y() : c.bounds_min.y() - margin.y(),
                   (corner & 4) ? c.bounds_max.z() + margin.z() : c.bounds_min.z());
      t_box.Extend(frame.region_frame.A * (x - frame.region_frame.origin));
    }
  }
  // the unbounded case depends on the frame: remesh only when its box moved noticeably
  const bool box_changed = !region_cached || ((t_box.min - cached_t_box.min).norm() +
                                                  (t_box.max - cached_t_box.max).norm() >
                                              1e-3 * (t_box.max - t_box.min).norm());
  if (!region_cached || !SameRegion(region, cached_region) || box_changed) {
    Upload(gl, TriangulateRegion(region, t_box, 40), region_mesh);
    cached_region = region;
    cached_t_box = t_box;
    region_cached = true;
  }

  // x = A_bar T + origin; normals are covectors: n_world = A^T n_T
  Eigen::Matrix4f model = Eigen::Matrix4f::Identity();
  model.block<3, 3>(0, 0) = frame.region_frame.A_bar.cast<float>();
  model.block<3, 1>(0, 3) = frame.region_frame.origin.cast<float>();
  const Eigen::Matrix3f normal_matrix = frame.region_frame.A.transpose().cast<float>();
  const GLuint p = mesh_program;
  UseMeshProgram(frame, model, normal_matrix, view_proj, light);
  gl.Uniform1f(Uniform(p, "u_specular"), 0.15f);
  const Rgba& fill = palette::kRegionFill;

  // translucent: far side first, then near side, neither writing depth; a mirroring A_bar
  // flips the winding
  gl.DepthMask(GL_FALSE);
  gl.Enable(GL_CULL_FACE);
  gl.FrontFace(frame.region_frame.A_bar.determinant() >= 0.0 ? GL_CCW : GL_CW);
  gl.CullFace(GL_FRONT);
  gl.Uniform4f(Uniform(p, "u_colour"), fill.r, fill.g, fill.b, 0.6f * fill.a);
  gl.Uniform1f(Uniform(p, "u_fresnel"), 0.0f);
  DrawMesh(gl, region_mesh);
  gl.CullFace(GL_BACK);
  gl.Uniform4f(Uniform(p, "u_colour"), fill.r, fill.g, fill.b, fill.a);
  gl.Uniform1f(Uniform(p, "u_fresnel"), 0.55f);
  DrawMesh(gl, region_mesh);
  gl.Disable(GL_CULL_FACE);
  gl.FrontFace(GL_CCW);
  gl.DepthMask(GL_TRUE);
}

void OffscreenRenderer::Impl::DrawScene3D(const FrameDescription& frame) {
  const Camera& camera = frame.camera;
  const PixelSpace ps{static_cast<double>(width), static_cast<double>(height)};
  const int scale = TextScale(width, height);
  const Mat4 view_proj = WorldToClip(camera, width, height);
  const Eigen::Matrix4f vp = ToFloat(view_proj);
  // key light above and a little left of the camera
  const Vec3 forward = (camera.target - camera.eye).normalized();
  Vec3 right = forward.cross(camera.up);
  right = right.norm() > 1e-9 ? right.normalized() : Vec3::UnitX();
  const Vec3 light = (-0.5 * forward + 1.0 * camera.up.normalized() - 0.4 * right).normalized();

  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LEQUAL);

  // ground with its grid, then the robots' shadows on it
  const double ground_z = camera.bounds_min.z();
  const Vec3 extent = camera.bounds_max - camera.bounds_min;
  const double reach = 0.65 * std::max(extent.x(), extent.y());
  const Eigen::Vector2d mid = 0.5 * (camera.bounds_min + camera.bounds_max).head<2>();
  {
    const GLuint p = ground_program;
    gl.UseProgram(p);
    gl.UniformMatrix4fv(Uniform(p, "u_view_proj"), 1, GL_FALSE, vp.data());
    gl.Uniform1i(Uniform(p, "u_mode"), 0);
    gl.Uniform1f(Uniform(p, "u_spacing"), static_cast<float>(GroundGridSpacing(camera)));
    gl.Uniform2f(Uniform(p, "u_centre"), static_cast<float>(mid.x()), static_cast<float>(mid.y()));
    gl.Uniform2f(Uniform(p, "u_half"), static_cast<float>(reach), static_cast<float>(reach));
    const Rgba &base = palette::kGround, &minor = palette::kGridMinor, &major = palette::kGridMajor;
    gl.Uniform4f(Uniform(p, "u_base"), base.r, base.g, base.b, base.a);
    gl.Uniform4f(Uniform(p, "u_minor"), minor.r, minor.g, minor.b, minor.a);
    gl.Uniform4f(Uniform(p, "u_major"), major.r, major.g, major.b, major.a);
    std::vector<float> quad;
    const double xs[6] = {-1, 1, 1, -1, 1, -1}, ys[6] = {-1, -1, 1, -1, 1, 1};
    for (int i = 0; i < 6; ++i)
      quad.insert(quad.end(), {static_cast<float>(mid.x() + reach * xs[i]),
                               static_cast<float>(mid.y() + reach * ys[i]),
                               static_cast<float>(ground_z), 0.0f, 0.0f, 0.0f});
    DrawStream(gl, ground_stream, quad);

    // shadow decals, lifted a hair above the ground, fainter for robots high above it
    std::vector<float> shadows;
    const float lift = static_cast<float>(1e-4 * std::max(extent.norm(), 1e-3));
    for (const FrameRobot& robot : frame.robots) {
      const double height_above = std::max(robot.position.z() - ground_z, 0.0);
      const double r = 1.3 * robot.radius + 0.15 * height_above;
      const float strength = static_cast<float>(
          palette::kShadow.a / (1.0 + height_above / std::max(4.0 * robot.radius, 1e-9)));
      for (int i = 0; i < 6; ++i)
        shadows.insert(shadows.end(),
                       {static_cast<float>(robot.position.x() + r * xs[i]),
                        static_cast<float>(robot.position.y() + r * ys[i]),
                        static_cast<float>(ground_z) + lift, static_cast<float>(xs[i]),
                        static_cast<float>(ys[i]), strength});
    }
    gl.Uniform1i(Uniform(p, "u_mode"), 1);
    gl.DepthMask(GL_FALSE);
    DrawStream(gl, ground_stream, shadows);
    gl.DepthMask(GL_TRUE);
  }

  // obstacles: opaque lit surfaces, before the robots so that their silhouettes blend over them
  DrawObstacles3D(frame, view_proj, light);

  // robots: lit spheres of their true radius (impostors), far to near so that each
  // anti-aliased silhouette blends over what lies behind it
  {
    std::vector<const FrameRobot*> order;
    for (const FrameRobot& robot : frame.robots) order.push_back(&robot);
    std::sort(order.begin(), order.end(), [&](const FrameRobot* a, const FrameRobot* b) {
      return (a->position - camera.eye).dot(forward) > (b->position - camera.eye).dot(forward);
    });
    std::vector<float> quads;
    const double corners[6][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, -1}, {1, 1}, {-1, 1}};
    for (const FrameRobot* robot_pointer : order) {
      const FrameRobot& robot = *robot_pointer;
      const Rgba c = RobotColour(robot.state);
      for (const auto& corner : corners)
        quads.insert(
            quads.end(),
            {static_cast<float>(robot.position.x()), static_cast<float>(robot.position.y()),
             static_cast<float>(robot.position.z()), static_cast<float>(robot.radius), c.r, c.g,
             c.b, 1.0f, static_cast<float>(corner[0]), static_cast<float>(corner[1])});
    }
    const Mat4 view = ViewMatrix(camera);
    const Eigen::Matrix4f view_f = view.cast<float>();
    const Eigen::Matrix4f proj_f = (view_proj * view.inverse()).cast<float>();
    const Eigen::Matrix3f view_to_world = view.block<3, 3>(0, 0).transpose().cast<float>();
    const Eigen::Vector3f light_view = (view.block<3, 3>(0, 0) * light).cast<float>();
    const GLuint p = sphere_program;
    gl.UseProgram(p);
    gl.UniformMatrix4fv(Uniform(p, "u_view"), 1, GL_FALSE, view_f.data());
    gl.UniformMatrix4fv(Uniform(p, "u_proj"), 1, GL_FALSE, proj_f.data());
    gl.UniformMatrix3fv(Uniform(p, "u_view_to_world"), 1, GL_FALSE, view_to_world.data());
    gl.Uniform3f(Uniform(p, "u_light"), light_view.x(), light_view.y(), light_view.z());
    DrawStream(gl, sphere_stream, quads);
  }

  // trails and the centre path: screen-space lines with depth, not writing depth
  {
    std::vector<float> lines;
    const auto add = [&](const std::vector<Vec3>& path, const Rgba& colour, double half_width,
                         bool fade, bool dashed) {
      std::vector<LinePoint> run;
      const double n = static_cast<double>(path.size());
      for (size_t i = 0; i < path.size(); ++i) {
        const PixelPoint q = WorldToPixel(view_proj, width, height, path[i]);
        if (!q.in_front || q.depth < 0.0 || q.depth > 1.0) {
          AddPolyline(lines, ps, run, colour, half_width, dashed);  // break at the near plane
          run.clear();
          continue;
        }
        const float alpha = fade ? static_cast<float>((i + 1) / n) : 1.0f;
        run.push_back({q.x, q.y, 2.0 * q.depth - 1.0, alpha});
      }
      AddPolyline(lines, ps, run, colour, half_width, dashed);
    };
    add(frame.centre_path, palette::kCentrePath, 0.6 * scale, false, true);
    for (const std::vector<Vec3>& trail : frame.trails)
      add(trail, palette::kTrail, 0.55 * scale, true, false);
    gl.DepthMask(GL_FALSE);
    DrawLines(lines, scale);
    gl.DepthMask(GL_TRUE);
  }

  DrawRegion3D(frame, view_proj, light);
  gl.Disable(GL_DEPTH_TEST);
}

void OffscreenRenderer::Impl::DrawOverlay(const FrameDescription& frame) {
  const PixelSpace ps{static_cast<double>(width), static_cast<double>(height)};
  const int s = TextScale(width, height);
  const int margin = 6 * s, pad = 4 * s;
  const int text_h = kGlyphHeight * s;
  std::vector<float> solid, discs, text;

  // HUD, top left
  if (!frame.hud.empty()) {
    const std::string hud = WrapText(frame.hud, width - 2 * (margin + pad), s);
    const int w = TextWidth(hud, s), h = TextHeight(hud, s);
    AddPanel(solid, ps, margin, margin, margin + w + 2 * pad, margin + h + 2 * pad);
    AddText(text, ps, hud, margin + pad, margin + pad, s);
  }

  // bottom left: the scale bar (2D) or the grid spacing (3D)
  const int bottom = height - margin;
  if (!frame.scale_bar) {
    // nothing bottom left
  } else if (frame.dim == 2) {
    const ScaleBar bar = ChooseScaleBar(frame.camera.metres_per_pixel, width);
    const int bar_px = static_cast<int>(std::lround(bar.length_px));
    const int label_w = TextWidth(bar.label, s);
    const int content_w = std::max(bar_px, label_w);
    const int tick_h = 4 * s, thick = std::max(2, s + 1);
    const int panel_h = text_h + 3 * s + tick_h + 2 * pad;
    const int x0 = margin, y0 = bottom - panel_h;
    AddPanel(solid, ps, x0, y0, x0 + content_w + 2 * pad, bottom);
    const int bar_x = x0 + pad + (content_w - bar_px) / 2;
    const int bar_bottom = bottom - pad;
    AddRect(solid, ps, bar_x, bar_bottom - thick, bar_x + bar_px, bar_bottom, palette::kScaleBar);
    AddRect(solid, ps, bar_x, bar_bottom - tick_h, bar_x + thick, bar_bottom, palette::kScaleBar);
    AddRect(solid, ps, bar_x + bar_px - thick, bar_bottom - tick_h, bar_x + bar_px, bar_bottom,
            palette::kScaleBar);
    AddText(text, ps, bar.label, x0 + pad + (content_w - label_w) / 2, y0 + pad, s);
  } else {
    const std::string label = "grid " + FormatLength(GroundGridSpacing(frame.camera));
    const int w = TextWidth(label, s);
    AddPanel(solid, ps, margin, bottom - text_h - 2 * pad, margin + w + 2 * pad, bottom);
    AddText(text, ps, label, margin + pad, bottom - text_h - pad, s);
  }

  // legend, bottom right
  if (frame.legend) {
    struct Entry {
      const char* label;
      FrameRobot::State state;
    };
    const Entry entries[] = {{"inside", FrameRobot::State::kInside},
                             {"outside", FrameRobot::State::kOutside},
                             {"too close", FrameRobot::State::kTooClose}};
    const int mark = text_h, gap = 3 * s, spacing = 8 * s;
    int w = 0;
    for (const Entry& e : entries) w += mark + gap + TextWidth(e.label, s);
    w += spacing * 2;
    const int x0 = width - margin - w - 2 * pad, y0 = bottom - text_h - 2 * pad;
    AddPanel(solid, ps, x0, y0, width - margin, bottom);
    int x = x0 + pad;
    for (const Entry& e : entries) {
      AddDisc(discs, ps, x + 0.5 * mark, y0 + pad + 0.5 * text_h - 0.5 * s, 0.42 * mark,
              RobotColour(e.state));
      x += mark + gap;
      AddText(text, ps, e.label, x, y0 + pad, s);
      x += TextWidth(e.label, s) + spacing;
    }
  }

  gl.UseProgram(solid_program);
  DrawStream(gl, solid_stream, solid);
  gl.UseProgram(disc_program);
  const Rgba& edge = palette::kRobotEdge;
  gl.Uniform4f(Uniform(disc_program, "u_edge"), edge.r, edge.g, edge.b, edge.a);
  DrawStream(gl, disc_stream, discs);
  gl.UseProgram(text_program);
  gl.ActiveTexture(GL_TEXTURE0);
  gl.BindTexture(GL_TEXTURE_2D, font_texture);
  gl.Uniform1i(Uniform(text_program, "u_font"), 0);
  const Rgba& ink = palette::kText;
  gl.Uniform4f(Uniform(text_program, "u_colour"), ink.r, ink.g, ink.b, ink.a);
  DrawStream(gl, text_stream, text);
}

void OffscreenRenderer::Impl::Draw(const FrameDescription& frame) {
  // every 2D primitive is anti-aliased in its fragment shader (coverage from a distance in
  // px), so 2D draws straight into the single-sampled buffer; 3D needs multisampling for the
  // meshes' edges. llvmpipe blends every sample, so this halves the cost of a 2D frame.
  const bool multisample = frame.dim == 3;
  gl.BindFramebuffer(GL_FRAMEBUFFER, multisample ? ms_fbo : resolve_fbo);
  gl.Viewport(0, 0, width, height);
  const Rgba& bg = palette::kBackground;
  gl.ClearColor(bg.r, bg.g, bg.b, 1.0f);
  gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  gl.Enable(GL_BLEND);
  gl.BlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);  // premultiplied alpha
  gl.Disable(GL_DEPTH_TEST);
  if (frame.dim == 2)
    DrawScene2D(frame);
  else
    DrawScene3D(frame);
  gl.Disable(GL_DEPTH_TEST);
  DrawOverlay(frame);

  // resolve the samples, then read back
  if (multisample) {
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, ms_fbo);
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo);
    gl.BlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  }
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, resolve_fbo);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  readback.resize(static_cast<size_t>(width) * height * 4);
  gl.ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, readback.data());
  const GLenum error = gl.GetError();
  if (error != GL_NO_ERROR)
    throw std::runtime_error("renderer: OpenGL error " + std::to_string(error) +
                             " while rendering a frame");
}

// ---------------------------------------------------------------------------------------------

OffscreenRenderer::OffscreenRenderer(int width, int height) : impl_(std::make_unique<Impl>()) {
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("renderer: width and height must be positive, got " +
                                std::to_string(width) + " x " + std::to_string(height));
  impl_->width = width;
  impl_->height = height;
  impl_->Setup();
}

OffscreenRenderer::~OffscreenRenderer() = default;
OffscreenRenderer::OffscreenRenderer(OffscreenRenderer&&) noexcept = default;
OffscreenRenderer& OffscreenRenderer::operator=(OffscreenRenderer&&) noexcept = default;

int OffscreenRenderer::width() const { return impl_->width; }
int OffscreenRenderer::height() const { return impl_->height; }
std::string OffscreenRenderer::GlInfo() const { return impl_->info; }

Image OffscreenRenderer::Render(const FrameDescription& frame) {
  Image image;
  RenderInto(frame, image);
  return image;
}

void OffscreenRenderer::RenderInto(const FrameDescription& frame, Image& out) {
  ValidateFrame(frame);
  if (frame.width != impl_->width || frame.height != impl_->height)
    throw std::invalid_argument("renderer: the frame is " + std::to_string(frame.width) + " x " +
                                std::to_string(frame.height) + " but the renderer is " +
                                std::to_string(impl_->width) + " x " +
                                std::to_string(impl_->height));
  impl_->MakeCurrent();
  impl_->Draw(frame);
  // GL rows run bottom up; Image rows top down
  const int w = impl_->width, h = impl_->height;
  const size_t row_bytes = static_cast<size_t>(w) * 4;
  out.width = w;
  out.height = h;
  out.rgba.resize(row_bytes * h);
  for (int y = 0; y < h; ++y)
    std::memcpy(out.rgba.data() + row_bytes * y, impl_->readback.data() + row_bytes * (h - 1 - y),
                row_bytes);
}

}  // namespace rt
