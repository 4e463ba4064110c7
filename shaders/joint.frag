#version 330
uniform mat4 u_proj;
uniform mat3 u_view_inv;   // view-to-world rotation
in vec4 v_color;
in vec3 v_center_view;
in float v_radius;
out vec4 f_color;
void main() {
    vec2 p = gl_PointCoord * 2.0 - 1.0;
    p.y = -p.y;
    float r2 = dot(p, p);
    if (r2 > 1.0) discard;
    vec3 nv = vec3(p, sqrt(1.0 - r2));           // view-space normal
    vec3 pv = v_center_view + nv * v_radius;      // view-space surface point
    vec4 clip = u_proj * vec4(pv, 1.0);
    gl_FragDepth = clamp(0.5 * clip.z / clip.w + 0.5, 0.0, 1.0);
    vec3 n = normalize(u_view_inv * nv);
    vec3 v = normalize(u_view_inv * vec3(0.0, 0.0, 1.0));
    vec3 key = normalize(vec3(0.4, 0.9, 0.5));
    vec3 fill = normalize(vec3(-0.6, 0.3, -0.4));
    float diff = max(dot(n, key), 0.0) * 0.75 + max(dot(n, fill), 0.0) * 0.25;
    float hemi = 0.5 + 0.5 * n.y;
    vec3 h = normalize(key + v);
    float spec = pow(max(dot(n, h), 0.0), 32.0) * 0.25;
    vec3 c = v_color.rgb * (0.28 + 0.22 * hemi + 0.75 * diff) + vec3(spec);
    float rim = pow(1.0 - nv.z, 2.0);
    c += v_color.a * (0.55 * rim * vec3(1.0, 1.0, 0.85) + 0.10);
    f_color = vec4(c, 1.0);
}
