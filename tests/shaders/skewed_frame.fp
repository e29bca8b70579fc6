// A classic mistake, for the project's tests: a tangent that is not perpendicular to the
// normal (a swizzle of it), and the weights not clamped: some samples go below the surface
// and weigh less than nothing, and values leave [0, 1]. (Otherwise assignment_correct.fp.)

uniform sampler2DRect DiffuseBuffer;
uniform sampler2DRect PositionBuffer;

#define MAX_RAYS 100
uniform int NumRays;
uniform vec3 SampleRays[MAX_RAYS];
uniform float SampleRadius;
uniform mat4 ProjectionMatrix;
uniform vec2 ScreenSize;
uniform float UnusedKnob;  // declared, never read

vec3 decode(vec2 e) {
    vec3 n;
    n.z = 2.0 * dot(e, e) - 1.0;
    n.xy = normalize(e) * sqrt(max(1.0 - n.z * n.z, 0.0));
    return n;
}

void main() {
    vec4 p = texture2DRect(PositionBuffer, gl_FragCoord.xy);
    if (p.z == 0.0) {
        gl_FragColor = vec4(1.0);
        return;
    }
    vec3 n = decode(vec2(texture2DRect(DiffuseBuffer, gl_FragCoord.xy).a, p.a));
    vec3 t = normalize(vec3(n.x, -n.z, n.y));
    vec3 b = normalize(cross(n, t));
    float open = 0.0;
    float total = 0.0;
    for (int i = 0; i < MAX_RAYS; i++) {
        if (i >= NumRays) break;
        vec3 r = SampleRays[i];
        vec3 d = t * r.x + b * r.y + n * r.z;
        float w = dot(normalize(d), n);
        vec3 sample = p.xyz + SampleRadius * d;
        vec4 clip = ProjectionMatrix * vec4(sample, 1.0);
        vec2 texel = (clip.xy / clip.w * 0.5 + 0.5) * ScreenSize;
        float stored = texture2DRect(PositionBuffer, texel).z;
        bool blocked = stored != 0.0 && stored > sample.z;
        total += w;
        if (!blocked) open += w;
    }
    float v = total > 0.0 ? open / total : 1.0;
    gl_FragColor = vec4(v, v, v, 1.0);
}
