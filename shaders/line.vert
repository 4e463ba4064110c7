#version 330
// Overlay lines and points in world metres (paths, markers).
uniform mat4 u_view_proj;
uniform float u_point_size;
in vec3 in_pos;
void main() {
    gl_Position = u_view_proj * vec4(in_pos, 1.0);
    gl_PointSize = u_point_size;
}
