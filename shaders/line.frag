#version 330
uniform vec4 u_color;
uniform float u_round;   // 1: round points
out vec4 f_color;
void main() {
    if (u_round > 0.5) {
        vec2 p = gl_PointCoord * 2.0 - 1.0;
        if (dot(p, p) > 1.0) discard;
    }
    f_color = u_color;
}
