#version 330
// Grid: thin lines every metre, stronger every 5 m, x axis red, z axis blue; fades with distance.
uniform vec3 u_eye;
in vec2 v_xz;
out vec4 f_color;
float gridline(vec2 p, float spacing) {
    vec2 g = abs(fract(p / spacing - 0.5) - 0.5) * spacing;
    vec2 w = fwidth(p) * 1.0;
    vec2 l = 1.0 - smoothstep(vec2(0.0), w, g);
    return max(l.x, l.y);
}
void main() {
    float d = length(v_xz - u_eye.xz);
    float fade = clamp(1.0 - d / 60.0, 0.0, 1.0);
    vec3 base = vec3(0.33, 0.35, 0.38);
    float g1 = gridline(v_xz, 1.0);
    float g5 = gridline(v_xz, 5.0);
    vec3 c = base;
    c = mix(c, vec3(0.46, 0.48, 0.52), g1 * 0.8);
    c = mix(c, vec3(0.58, 0.60, 0.64), g5);
    vec2 w = fwidth(v_xz) * 1.5;
    if (abs(v_xz.y) < w.y) c = vec3(0.75, 0.30, 0.30);
    if (abs(v_xz.x) < w.x) c = vec3(0.30, 0.45, 0.80);
    vec3 sky = vec3(0.20, 0.22, 0.25);
    f_color = vec4(mix(sky, c, fade), 1.0);
}
