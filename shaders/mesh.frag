#version 330
uniform vec3 u_eye;
uniform float u_shadow;
in vec3 v_normal;
in vec3 v_world;
in vec4 v_color;
out vec4 f_color;
void main() {
    if (u_shadow > 0.5) {
        // opaque (overlapping shadow triangles cannot darken twice), matched to the ground
        float fade = clamp(1.0 - length(v_world.xz - u_eye.xz) / 60.0, 0.0, 1.0);
        f_color = vec4(mix(vec3(0.20, 0.22, 0.25), vec3(0.215, 0.225, 0.245), fade), 1.0);
        return;
    }
    vec3 n = normalize(v_normal);
    vec3 v = normalize(u_eye - v_world);
    if (dot(n, v) < 0.0) n = -n;
    vec3 key = normalize(vec3(0.4, 0.9, 0.5));
    vec3 fill = normalize(vec3(-0.6, 0.3, -0.4));
    float diff = max(dot(n, key), 0.0) * 0.75 + max(dot(n, fill), 0.0) * 0.25;
    float hemi = 0.5 + 0.5 * n.y;
    vec3 h = normalize(key + v);
    float spec = pow(max(dot(n, h), 0.0), 32.0) * 0.25;
    vec3 base = v_color.rgb;
    vec3 c = base * (0.28 + 0.22 * hemi + 0.75 * diff) + vec3(spec);
    float rim = pow(1.0 - max(dot(n, v), 0.0), 2.0);
    c += v_color.a * (0.55 * rim * vec3(1.0, 1.0, 0.85) + 0.10);
    f_color = vec4(c, 1.0);
}
