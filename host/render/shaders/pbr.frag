#version 300 es
// glTF's metallic-roughness PBR (the spec's appendix B): GGX distribution, height-
// correlated Smith visibility, Schlick Fresnel; one directional light, and image-based
// ambient light from a small environment cube (diffuse from its order-2 spherical
// harmonics, specular from its mips, prefiltered by roughness, with Karis' analytic
// split-sum term). Linear light is tone-mapped (Khronos PBR Neutral) and encoded to
// sRGB, the camera image's encoding. Output is premultiplied, as lit.frag's.
//
// Soft occlusion edges as lit.frag (ARKIOSK_SOFT, linked twice by the compositor).
#ifndef ARKIOSK_SOFT
#define ARKIOSK_SOFT 1
#endif
precision highp float;
uniform highp sampler2D u_real_z;
uniform bool u_real_z_bottom_up;
uniform vec2 u_viewport;
uniform float u_real_scale;
uniform float u_ramp_fraction;
uniform float u_min_ramp_m;
uniform float u_radius_px;

uniform vec4 u_base_colour;
uniform float u_metallic, u_roughness;
uniform vec3 u_emissive;
uniform float u_normal_scale, u_occlusion_strength;
uniform int u_alpha_mode;  // 0 opaque, 1 mask, 2 blend
uniform float u_alpha_cutoff;
uniform bool u_has_base, u_has_mr, u_has_normal, u_has_occlusion, u_has_emissive;
uniform sampler2D u_base_tex, u_mr_tex, u_normal_tex, u_occlusion_tex, u_emissive_tex;

uniform vec3 u_to_light;      // camera frame, unit
uniform vec3 u_light;         // the directional light's illuminance, linear RGB
uniform vec3 u_ambient;       // scales the environment (the light estimate)
uniform mat3 u_world_from_camera;
uniform vec3 u_sh[9];         // the environment's irradiance / pi, world frame
uniform samplerCube u_env;    // radiance, world frame, mip = roughness * u_env_levels
uniform float u_env_levels;
uniform float u_exposure;

in vec3 v_normal;
in vec3 v_view;
in float v_z;
in vec2 v_uv;
in vec4 v_colour;
out vec4 o_colour;

const float PI = 3.14159265;

#if ARKIOSK_SOFT
float visibility(vec2 window) {
  ivec2 size = textureSize(u_real_z, 0);
  vec2 uv = window / u_viewport;
  if (!u_real_z_bottom_up) uv.y = 1.0 - uv.y;
  ivec2 pixel = clamp(ivec2(uv * vec2(size)), ivec2(0), size - 1);
  float real = texelFetch(u_real_z, pixel, 0).r;
  if (!(real > 0.0) || (floatBitsToUint(real) & 0x7f800000u) == 0x7f800000u) return 1.0;
  float ramp = max(u_ramp_fraction * v_z, u_min_ramp_m);
  return clamp(0.5 + (real * u_real_scale - v_z) / ramp, 0.0, 1.0);
}
#endif

// The normal map's normal, in a frame built from the screen-space derivatives of the
// position and the texture coordinates (no tangent attribute needed; Schüler 2013).
vec3 mapped_normal(vec3 n) {
  vec3 dp1 = dFdx(v_view), dp2 = dFdy(v_view);
  vec2 duv1 = dFdx(v_uv), duv2 = dFdy(v_uv);
  vec3 dp2perp = cross(dp2, n), dp1perp = cross(n, dp1);
  vec3 t = dp2perp * duv1.x + dp1perp * duv2.x;
  vec3 b = dp2perp * duv1.y + dp1perp * duv2.y;
  float scale = inversesqrt(max(max(dot(t, t), dot(b, b)), 1e-20));
  vec3 m = texture(u_normal_tex, v_uv).xyz * 2.0 - 1.0;
  // glTF's green points up the image, against v (texture coordinates start at its top).
  m.y = -m.y;
  m.xy *= u_normal_scale;
  return normalize(mat3(t * scale, b * scale, n) * m);
}

vec3 irradiance(vec3 n) {  // / pi, from the SH coefficients (Ramamoorthi & Hanrahan 2001)
  return max(u_sh[0] + u_sh[1] * n.y + u_sh[2] * n.z + u_sh[3] * n.x + u_sh[4] * n.x * n.y + u_sh[5] * n.y * n.z +
                 u_sh[6] * (3.0 * n.z * n.z - 1.0) + u_sh[7] * n.x * n.z + u_sh[8] * (n.x * n.x - n.y * n.y),
             vec3(0.0));
}

vec3 env_brdf(vec3 f0, float roughness, float n_v) {  // Karis, "Physically Based Shading on Mobile"
  const vec4 c0 = vec4(-1.0, -0.0275, -0.572, 0.022);
  const vec4 c1 = vec4(1.0, 0.0425, 1.04, -0.04);
  vec4 r = roughness * c0 + c1;
  float a004 = min(r.x * r.x, exp2(-9.28 * n_v)) * r.x + r.y;
  vec2 ab = vec2(-1.04, 1.04) * a004 + r.zw;
  return f0 * ab.x + ab.y;
}

vec3 neutral(vec3 c) {  // Khronos PBR Neutral tone mapping
  const float start = 0.8 - 0.04, desaturation = 0.15;
  float x = min(c.r, min(c.g, c.b));
  float offset = x < 0.08 ? x - 6.25 * x * x : 0.04;
  c -= offset;
  float peak = max(c.r, max(c.g, c.b));
  if (peak < start) return c;
  float d = 1.0 - start;
  float new_peak = 1.0 - d * d / (peak + d - start);
  c *= new_peak / peak;
  float g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
  return mix(c, vec3(new_peak), g);
}

vec3 to_srgb(vec3 c) {
  c = clamp(c, 0.0, 1.0);
  return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}

void main() {
  vec4 base = u_base_colour * v_colour;
  if (u_has_base) base *= texture(u_base_tex, v_uv);
  float alpha = base.a;
  if (u_alpha_mode == 1) {
    if (alpha < u_alpha_cutoff) discard;
    alpha = 1.0;
  } else if (u_alpha_mode == 0) {
    alpha = 1.0;
  }
  float metallic = u_metallic, roughness = u_roughness;
  if (u_has_mr) {
    vec4 mr = texture(u_mr_tex, v_uv);
    roughness *= mr.g;
    metallic *= mr.b;
  }
  roughness = clamp(roughness, 0.03, 1.0);
  vec3 n = normalize(v_normal);
  vec3 v = normalize(-v_view);
  if (!gl_FrontFacing) n = -n;  // double-sided: the back face's own normal
  if (u_has_normal) n = mapped_normal(n);
  float n_v = clamp(dot(n, v), 1e-4, 1.0);
  vec3 f0 = mix(vec3(0.04), base.rgb, metallic);
  vec3 diffuse_colour = base.rgb * (1.0 - metallic);

  vec3 l = u_to_light, h = normalize(l + v);
  float n_l = clamp(dot(n, l), 0.0, 1.0), n_h = clamp(dot(n, h), 0.0, 1.0), v_h = clamp(dot(v, h), 0.0, 1.0);
  float a2 = roughness * roughness * roughness * roughness;
  float d = a2 / (PI * pow(n_h * n_h * (a2 - 1.0) + 1.0, 2.0));
  float vis = 0.5 / (n_l * sqrt(n_v * n_v * (1.0 - a2) + a2) + n_v * sqrt(n_l * n_l * (1.0 - a2) + a2) + 1e-7);
  vec3 f = f0 + (1.0 - f0) * pow(1.0 - v_h, 5.0);
  vec3 direct = ((1.0 - f) * diffuse_colour / PI + f * d * vis) * u_light * n_l;

  vec3 n_world = u_world_from_camera * n;
  vec3 r_world = u_world_from_camera * reflect(-v, n);
  float ao = u_has_occlusion ? 1.0 + u_occlusion_strength * (texture(u_occlusion_tex, v_uv).r - 1.0) : 1.0;
  vec3 ambient = (diffuse_colour * irradiance(n_world) +
                  textureLod(u_env, r_world, roughness * u_env_levels).rgb * env_brdf(f0, roughness, n_v)) *
                 u_ambient * ao;
  vec3 emissive = u_emissive;
  if (u_has_emissive) emissive *= texture(u_emissive_tex, v_uv).rgb;
  vec3 c = to_srgb(neutral((direct + ambient + emissive) * u_exposure));

  float a = alpha;
#if ARKIOSK_SOFT
  {
    vec2 p = gl_FragCoord.xy;
    float r = u_radius_px;
    float cover = 0.5 * visibility(p) + 0.125 * (visibility(p + vec2(r, 0.0)) + visibility(p - vec2(r, 0.0)) +
                                                 visibility(p + vec2(0.0, r)) + visibility(p - vec2(0.0, r)));
    if (cover <= 0.0) discard;
    a *= cover;
  }
#endif
  o_colour = vec4(c * a, a);
}
