#version 330
// A large ground quad at y = 0; the grid is drawn procedurally in the fragment shader.
uniform mat4 u_view_proj;
uniform float u_extent;
uniform vec2 u_center;
in vec2 in_xz;
out vec2 v_xz;
void main() {
    v_xz = u_center + in_xz * u_extent;
    gl_Position = u_view_proj * vec4(v_xz.x, 0.0, v_xz.y, 1.0);
}
