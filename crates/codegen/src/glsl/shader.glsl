//@ declarations
// Camera: u_inverseViewProjection maps clip space to world space; a pixel's ray runs from its
// point on the near plane (clip z = -1) to its point on the far plane (z = 1).
uniform mat4 u_inverseViewProjection;
uniform vec2 u_resolution;
// The model's parameters a[1..]: set them without recompiling.
uniform float u_a[$PARAM_SLOTS];
// The cross-section: where enabled, points with dot(normal, p) > offset are cut away.
uniform vec3 u_planeNormal;
uniform float u_planeOffset;
uniform bool u_planeEnabled;
// Directions towards the key light and the rim light, in world space.
uniform vec3 u_light;
uniform vec3 u_rimLight;
// The step bound L (step = |f| / L) everywhere; 0 or less uses the estimates per cell.
uniform float u_lipschitz;

out vec4 fragColor;

// The box traced, and L estimated from the field's slopes in each of CELLS³ cells of it
// and their neighbours (docs/CODEGEN.md).
const vec3 BOX_MIN = $BOX_MIN;
const vec3 BOX_MAX = $BOX_MAX;
const int CELLS = $CELLS;
const float CELL_LIPSCHITZ[$CELL_COUNT] = float[$CELL_COUNT]($CELL_LIPSCHITZ);
const int MAX_STEPS = 1024;
const int BISECTIONS = 24;

//@ main
// The ray's parameter interval inside the box and on the kept side of the plane, and which
// boundary it enters through (0: box face, 1: plane); false if empty.
bool clip_ray(vec3 ro, vec3 rd, out float t0, out float t1, out int entry) {
  vec3 inv = 1.0 / rd;
  vec3 ta = (BOX_MIN - ro) * inv, tb = (BOX_MAX - ro) * inv;
  vec3 lo = min(ta, tb), hi = max(ta, tb);
  t0 = max(max(lo.x, lo.y), max(lo.z, 0.0));
  t1 = min(hi.x, min(hi.y, hi.z));
  entry = 0;
  if (u_planeEnabled) {
    float d = dot(u_planeNormal, rd);
    float room = u_planeOffset - dot(u_planeNormal, ro);
    if (abs(d) < 1e-12) {
      if (room < 0.0) return false;
    } else if (d > 0.0) {
      t1 = min(t1, room / d);
    } else if (room / d > t0) {
      t0 = room / d;
      entry = 1;
    }
  }
  return t0 < t1;
}

// L at p: valid for steps up to a cell's size from there.
float lipschitz_at(vec3 p) {
  if (u_lipschitz > 0.0) return u_lipschitz;
  ivec3 c = clamp(ivec3(floor((p - BOX_MIN) / (BOX_MAX - BOX_MIN) * float(CELLS))), ivec3(0), ivec3(CELLS - 1));
  return CELL_LIPSCHITZ[(c.x * CELLS + c.y) * CELLS + c.z];
}

// Shading as three.js shades the viewer's meshes (web/js/viewer.js): colours are sRGB, lit in
// linear light as its MeshStandardMaterial (roughness 0.55, metalness 0.05) is under the
// viewer's hemisphere, key and rim lights, and written out as sRGB (its `outputColorSpace`).
const float ROUGHNESS = 0.55;
const float METALNESS = 0.05;
const float PI = 3.141592653589793;
// three.js puts a hemisphere light's sky at its default up, +y, and the viewer leaves it there.
const vec3 SKY_DIRECTION = vec3(0.0, 1.0, 0.0);

vec3 srgb_to_linear(vec3 c) {
  // As the mesh's colour bytes: clamped, NaN black.
  c = mix(clamp(c, 0.0, 1.0), vec3(0.0), isnan(c));
  return mix(pow(c * 0.9478672986 + 0.0521327014, vec3(2.4)), c * 0.0773993808, lessThan(c, vec3(0.04045)));
}

vec3 linear_to_srgb(vec3 c) {
  c = max(c, 0.0);
  return mix(pow(c, vec3(0.41666)) * 1.055 - 0.055, c * 12.92, lessThanEqual(c, vec3(0.0031308)));
}

// The split-sum terms (scale, bias) of the specular reflectance, by Karis's fit of the table
// three.js samples.
vec2 dfg(float dotNV) {
  vec4 r = ROUGHNESS * vec4(-1.0, -0.0275, -0.572, 0.022) + vec4(1.0, 0.0425, 1.04, -0.04);
  float a004 = min(r.x * r.x, exp2(-9.28 * dotNV)) * r.x + r.y;
  return vec2(-1.04, 1.04) * a004 + r.zw;
}

// A directional light of radiance `radiance` from `l`: GGX specular (Smith-correlated
// visibility, Schlick's Fresnel), and Lambert diffuse for what the surface does not reflect.
vec3 direct_light(vec3 n, vec3 v, vec3 l, vec3 radiance, vec3 diffuse, vec3 f0, vec3 compensation) {
  vec3 h = normalize(l + v);
  float dotNL = clamp(dot(n, l), 0.0, 1.0), dotNV = clamp(dot(n, v), 0.0, 1.0);
  float dotNH = clamp(dot(n, h), 0.0, 1.0), dotVH = clamp(dot(v, h), 0.0, 1.0);
  float fresnel = exp2((-5.55473 * dotVH - 6.98316) * dotVH);
  float a2 = ROUGHNESS * ROUGHNESS * ROUGHNESS * ROUGHNESS;
  float visibility = 0.5 / max(dotNL * sqrt(a2 + (1.0 - a2) * dotNV * dotNV) + dotNV * sqrt(a2 + (1.0 - a2) * dotNL * dotNL), 1e-6);
  float d = dotNH * dotNH * (a2 - 1.0) + 1.0;
  vec3 specular = (f0 * (1.0 - fresnel) + fresnel) * visibility * a2 / (PI * d * d) * compensation;
  float dielectric = 0.04 * (1.0 - fresnel) + fresnel;
  return dotNL * radiance * (specular + diffuse / PI * (1.0 - dielectric));
}

// The sRGB colour of a surface of sRGB colour `colour`, normal n, seen from direction v.
vec3 shade(vec3 colour, vec3 n, vec3 v) {
  vec3 albedo = srgb_to_linear(colour);
  vec3 diffuse = albedo * (1.0 - METALNESS);
  vec3 f0 = mix(vec3(0.04), albedo, METALNESS);
  vec2 ab = dfg(clamp(dot(n, v), 0.0, 1.0));
  vec3 compensation = 1.0 + f0 * (1.0 / (ab.x + ab.y) - 1.0);
  // The hemisphere light, less what single and multiple scattering reflect.
  vec3 sky = srgb_to_linear(vec3(242.0, 244.0, 255.0) / 255.0) * 1.3;
  vec3 ground = srgb_to_linear(vec3(58.0, 48.0, 38.0) / 255.0) * 1.3;
  vec3 irradiance = mix(ground, sky, 0.5 * dot(n, SKY_DIRECTION) + 0.5);
  float single = 0.04 * ab.x + ab.y, escaped = 1.0 - ab.x - ab.y, average = 0.04 + 0.96 * 0.047619;
  float multiple = single * average / (1.0 - escaped * average) * escaped;
  vec3 light = irradiance * diffuse / PI * (1.0 - single - multiple);
  light += direct_light(n, v, normalize(u_light), vec3(2.0), diffuse, f0, compensation);
  vec3 rim = srgb_to_linear(vec3(200.0, 216.0, 255.0) / 255.0) * 0.7;
  light += direct_light(n, v, normalize(u_rimLight), rim, diffuse, f0, compensation);
  return linear_to_srgb(light);
}

// The outward normal of the box face a point on it lies on.
vec3 box_normal(vec3 p) {
  vec3 size = BOX_MAX - BOX_MIN;
  vec3 a = abs(p - BOX_MIN) / size, b = abs(p - BOX_MAX) / size;
  vec3 n = vec3(0.0);
  float best = 1e30;
  for (int k = 0; k < 3; k++) {
    if (a[k] < best) { best = a[k]; n = vec3(0.0); n[k] = -1.0; }
    if (b[k] < best) { best = b[k]; n = vec3(0.0); n[k] = 1.0; }
  }
  return n;
}

void main() {
  vec2 ndc = gl_FragCoord.xy / u_resolution * 2.0 - 1.0;
  vec4 near = u_inverseViewProjection * vec4(ndc, -1.0, 1.0);
  vec4 far = u_inverseViewProjection * vec4(ndc, 1.0, 1.0);
  vec3 ro = near.xyz / near.w;
  vec3 rd = normalize(far.xyz / far.w - ro);
  float t0, t1;
  int entry;
  fragColor = vec4(0.0);
  if (!clip_ray(ro, rd, t0, t1, entry)) return;
  float diagonal = length(BOX_MAX - BOX_MIN);
  vec3 cell = (BOX_MAX - BOX_MIN) / float(CELLS);
  // The smallest step samples f densely where |f| / L is smaller, so MAX_STEPS steps always
  // reach the end of the ray; the largest keeps a step within the cells its bound covers.
  float minStep = diagonal / float(MAX_STEPS - 24), maxStep = min(diagonal / 64.0, min(cell.x, min(cell.y, cell.z)));
  float t = t0;
  float f = shape(ro + rd * t);
  float inside = -1.0;
  vec3 normal = vec3(0.0);
  if (f >= 0.0) {
    // The solid is cut open by the box or the plane here.
    inside = t;
    normal = entry == 1 ? u_planeNormal : box_normal(ro + rd * t);
  } else {
    for (int i = 0; i < MAX_STEPS; i++) {
      // Written so that a NaN f (where the model faults) or a flat cell's L of 0 still steps.
      float stride = abs(f) / max(lipschitz_at(ro + rd * t), 1e-20);
      float next = min(t + (stride > minStep ? min(stride, maxStep) : minStep), t1);
      float g = shape(ro + rd * next);
      if (g >= 0.0) {
        // A sign change: bisect it down to the surface.
        float outside = t;
        inside = next;
        for (int k = 0; k < BISECTIONS; k++) {
          float mid = 0.5 * (outside + inside);
          if (shape(ro + rd * mid) >= 0.0) inside = mid; else outside = mid;
        }
        break;
      }
      if (next >= t1) break;
      t = next;
      f = g;
    }
    if (inside < 0.0) return;
    // The field grows inwards, so the outward normal is minus its gradient.
    vec3 p = ro + rd * inside;
    float h = diagonal * 1e-4;
    vec3 gradient = vec3(
      shape(p + vec3(h, 0.0, 0.0)) - shape(p - vec3(h, 0.0, 0.0)),
      shape(p + vec3(0.0, h, 0.0)) - shape(p - vec3(0.0, h, 0.0)),
      shape(p + vec3(0.0, 0.0, h)) - shape(p - vec3(0.0, 0.0, h)));
    normal = length(gradient) > 0.0 ? -normalize(gradient) : -rd;
  }
  if (dot(normal, rd) > 0.0) normal = -normal;
  // Attributes are written inside the solid: sample them just below the surface.
  vec3 colour;
  model(ro + rd * inside - normal * (diagonal * 2e-4), colour);
  fragColor = vec4(shade(colour, normal, -rd), 1.0);
}
