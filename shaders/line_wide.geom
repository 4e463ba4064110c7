#version 330
// Overlay lines wider than a pixel: each segment becomes a screen-space quad of u_width
// pixels (a core-profile GL draws no line wider than one); a segment with an end behind
// the eye is left out.
layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;
uniform vec2 u_viewport;  // pixels
uniform float u_width;    // pixels
void main() {
    vec4 a = gl_in[0].gl_Position, b = gl_in[1].gl_Position;
    if (a.w <= 1e-4 || b.w <= 1e-4) return;
    vec2 d = (b.xy / b.w - a.xy / a.w) * u_viewport;
    if (dot(d, d) < 1e-12) d = vec2(1.0, 0.0);
    vec2 n = normalize(vec2(-d.y, d.x)) * u_width / u_viewport;  // half the width, in NDC
    gl_Position = vec4(a.xy + n * a.w, a.zw); EmitVertex();
    gl_Position = vec4(a.xy - n * a.w, a.zw); EmitVertex();
    gl_Position = vec4(b.xy + n * b.w, b.zw); EmitVertex();
    gl_Position = vec4(b.xy - n * b.w, b.zw); EmitVertex();
    EndPrimitive();
}
