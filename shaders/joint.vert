#version 330
// Joint spheres as point-sprite impostors: one vertex per joint (cheap under software GL).
uniform mat4 u_view;
uniform mat4 u_proj;
uniform float u_viewport_h;
in vec3 in_center;     // world metres (offset included)
in vec4 in_color;      // rgb, a = highlight
in float in_radius;
out vec4 v_color;
out vec3 v_center_view;
out float v_radius;
void main() {
    vec4 cv = u_view * vec4(in_center, 1.0);
    v_center_view = cv.xyz;
    v_color = in_color;
    v_radius = in_radius;
    gl_Position = u_proj * cv;
    gl_PointSize = clamp(u_viewport_h * u_proj[1][1] * in_radius / max(gl_Position.w, 1e-4), 1.0, 255.0);
}
