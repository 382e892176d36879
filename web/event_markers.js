// The crack events on the 3D view: a point per nucleation, merger and separation (the growths
// are the crack lines themselves), drawn where its bond is, so it moves with the shell and, in
// the projected view, sits on the initial sphere. A marker shows once the time on screen has
// reached its event (the replay's frame time; the whole run once it has finished).

import * as THREE from 'three';
import { EVENT_STYLE, markedEvents } from './event_kinds.js';
import { STATE_GLSL } from './shaders.js';

const MARKER_VERT = /* glsl */ `
  ${STATE_GLSL}
  in vec2 bondNodes;
  in float eventTime;
  in vec3 kindColor;
  uniform float uTime;
  uniform float uPointPx;
  out vec3 vColor;
  void main() {
    vec3 p = shown(0.5 * (nodePosition(bondNodes.x) + nodePosition(bondNodes.y)));
    if (uProject > 0.5) p *= 1.003;
    vColor = kindColor;
    gl_Position = projectionMatrix * modelViewMatrix * vec4(p, 1.0);
    // Events still to come are not drawn (a zero size discards the point).
    gl_PointSize = eventTime <= uTime ? uPointPx : 0.0;
  }
`;

const MARKER_FRAG = /* glsl */ `
  precision highp float;
  in vec3 vColor;
  out vec4 outColor;
  void main() {
    vec2 d = gl_PointCoord - 0.5;
    if (dot(d, d) > 0.25) discard;
    outColor = vec4(dot(d, d) > 0.12 ? vec3(0.0) : vColor, 1.0);
  }
`;

export class EventMarkers {
  /** `view`: the ShellView whose scene and state texture the markers use. */
  constructor(view) {
    this.view = view;
    this.points = null;
    this.events = [];
    this.time = Infinity;
  }

  clear() {
    if (this.points) {
      this.view.scene.remove(this.points);
      this.points.geometry.dispose();
      this.points.material.dispose();
    }
    this.points = null;
    this.events = [];
  }

  /** The run's events (events.json's `events`, times in s); the view has its topology. */
  set(events) {
    this.clear();
    const topo = this.view.topo;
    if (!topo || !Array.isArray(events)) return;
    this.events = markedEvents(events).filter((e) => e.bond < topo.b);
    const m = this.events.length;
    const nodes = new Float32Array(2 * m), times = new Float32Array(m), colors = new Float32Array(3 * m);
    this.events.forEach((e, k) => {
      nodes.set([topo.bonds[2 * e.bond], topo.bonds[2 * e.bond + 1]], 2 * k);
      times[k] = e.time;
      // The hex colour's bytes as they are (THREE.Color would convert them to linear).
      const hex = parseInt(EVENT_STYLE[e.kind].color.slice(1), 16);
      colors.set([hex >> 16, (hex >> 8) & 255, hex & 255].map((x) => x / 255), 3 * k);
    });
    const g = new THREE.BufferGeometry();
    // `position` is unused by the shader but sets the vertex count.
    g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3 * m), 3));
    g.setAttribute('bondNodes', new THREE.BufferAttribute(nodes, 2));
    g.setAttribute('eventTime', new THREE.BufferAttribute(times, 1));
    g.setAttribute('kindColor', new THREE.BufferAttribute(colors, 3));
    const uniforms = { ...this.view.uniforms, uTime: { value: this.time }, uPointPx: { value: 9 * this.view.basePixelRatio } };
    this.points = new THREE.Points(g, new THREE.ShaderMaterial({
      glslVersion: THREE.GLSL3, uniforms, vertexShader: MARKER_VERT, fragmentShader: MARKER_FRAG, depthTest: true,
    }));
    this.points.frustumCulled = false;
    this.points.renderOrder = 2;
    this.view.scene.add(this.points);
    this.view.dirty = true;
  }

  /** Shows the events up to time `t` (s); Infinity: all. */
  setTime(t) {
    this.time = t;
    if (this.points) this.points.material.uniforms.uTime.value = Math.min(t, 3.4e38);
    this.view.dirty = true;
  }

  /** Hides or shows every marker (the tests compare the pixels both ways). */
  setHidden(on) {
    if (this.points) this.points.visible = !on;
    this.view.dirty = true;
  }

  /** How many markers are shown now (for the tests). */
  get shown() {
    return this.events.filter((e) => e.time <= this.time).length;
  }
}
