// The 3D view: the shell's triangles coloured by fragment, cracks as line segments.
//
// Every piece reads its node positions from one RGB32F texture with one texel per node (x, y, z):
// the whole triangles by their vertex index (the node), the corner tiles of the triangles
// spanning fragments and the cracks by the node attributes they carry. The tile and crack
// geometry is static per fragment change and allocated once per topology. A frame therefore
// costs one copy of the decoded positions (a memcpy: the texture's rows have the positions'
// layout) and one upload of 12 bytes per node, independent of the number of triangles, and no
// buffers are allocated per frame.
//
// A triangle spanning fragments is drawn as its three Voronoi corner tiles, each moving with its
// node, so colour boundaries run exactly along the dual Voronoi edges, where the cracks are
// drawn. Large shells draw coarse triangulations where they look the same (lod.js).

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { buildCoarse } from './lod.js';
import { GREY, PALETTE, paletteIndex } from './palette.js';
import { circumcentres, meanDistance } from './shell_geometry.js';
import { CRACK_FRAG, CRACK_VERT, MAIN_FRAG, MAIN_VERT, SPLIT_VERT } from './shaders.js';

export const BACKGROUND = 0xf3f4f6;

// A coarse level of detail is drawn while its triangles' edges are under this many pixels.
const LOD_EDGE_PX = 25;

export class ShellView {
  constructor(container) {
    this.container = container;
    // No MSAA: with a software rasteriser (SwiftShader) it costs several times the frame time.
    this.renderer = new THREE.WebGLRenderer({ antialias: false, powerPreference: 'high-performance' });
    this.basePixelRatio = Math.min(window.devicePixelRatio || 1, 2);
    this.resolutionScale = 1;
    this.renderer.setPixelRatio(this.basePixelRatio);
    this.renderer.setClearColor(BACKGROUND, 1);
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(35, 1, 0.01, 1000);
    this.camera.position.set(1.4, 1.1, 3.3);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.programmatic = false;
    this.controls.addEventListener('change', () => {
      this.dirty = true;
      if (!this.programmatic) this.userMoved = true;
    });
    // The fragment colours as bytes, the largest fragment's grey last.
    this.paletteBytes = new Uint8Array(3 * PALETTE.length + 3);
    [...PALETTE, GREY].forEach((hex, k) => {
      const c = new THREE.Color(hex);
      this.paletteBytes.set([c.r, c.g, c.b].map((x) => Math.round(x * 255)), 3 * k);
    });
    this.dirty = true;
    this.project = false;
    this.follow = true;
    this.userMoved = false;
    this.topo = null;
    this.pendingPositions = null;
    this.uniforms = null;
    this.renders = 0;
    this.lastRenderMs = 0;
    this.meanRadius = 0;
    const dbg = new URLSearchParams(location.search);
    this.debug = { noshell: dbg.has('noshell'), nocracks: dbg.has('nocracks'), front: dbg.has('front'), tri: Number(dbg.get('tri')) || 0, nolod: dbg.has('nolod') };
    if (dbg.has('pr')) {
      this.basePixelRatio = Number(dbg.get('pr'));
      this.renderer.setPixelRatio(this.basePixelRatio);
    }
    const ro = new ResizeObserver(() => this.resize());
    ro.observe(container);
    this.resize();
  }

  resize() {
    const fixed = this.fixedSize;
    const w = fixed ? fixed.width : Math.max(1, this.container.clientWidth);
    const h = fixed ? fixed.height : Math.max(1, this.container.clientHeight);
    this.renderer.setPixelRatio(fixed ? 1 : this.basePixelRatio * this.resolutionScale);
    this.renderer.setSize(w, h, false);
    this.renderer.domElement.style.width = '100%';
    this.renderer.domElement.style.height = '100%';
    // A fixed size is shown whole (letterboxed) in the page's viewport.
    this.renderer.domElement.style.objectFit = fixed ? 'contain' : '';
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    // Resizing the canvas clears it: draw again now, not at the next animation frame, or the
    // page shows a blank frame (a visible blink whenever the dynamic resolution changes).
    if (this.scene) this.render(true);
    else this.dirty = true;
  }

  /** Renders at `scale` x the device pixel ratio (dynamic resolution while streaming). */
  setResolutionScale(scale) {
    // Off while a fixed size is set.
    if (this.fixedSize || Math.abs(scale - this.resolutionScale) < 1e-3) return;
    this.resolutionScale = scale;
    this.resize();
  }

  /**
   * Draws exactly `size.width` x `size.height` pixels whatever the page's size and the
   * dynamic resolution (a video's frames), or the viewport's size again with null.
   */
  setFixedSize(size) {
    this.fixedSize = size;
    this.resolutionScale = 1;
    this.resize();
  }

  /** Drops the current shell (GPU buffers and textures included). */
  clear() {
    if (this.main) {
      for (const obj of [this.main, this.split, this.crackLines]) {
        this.scene.remove(obj);
        obj.geometry.dispose();
        obj.material.dispose();
      }
      this.stateTex.dispose();
    }
    this.main = this.split = this.crackLines = null;
    this.topo = null;
    this.pendingPositions = null;
    this.meanRadius = 0;
    this.dirty = true;
  }

  /** Allocates every buffer for a topology (once per run). */
  setTopology(topo) {
    this.clear();
    this.topo = topo;
    const { n, b, t, radius } = topo;

    // Per-node positions, read by every piece: texel i holds node i, so the texture's data is the
    // positions array itself (3 floats per node), padded to whole rows.
    const w = Math.min(2048, Math.max(1, n));
    const h = Math.ceil(n / w);
    this.stateData = new Float32Array(3 * w * h);
    this.stateData.set(topo.positions);
    this.stateTex = new THREE.DataTexture(this.stateData, w, h, THREE.RGBFormat, THREE.FloatType);
    this.stateTex.internalFormat = 'RGB32F';
    this.stateTex.needsUpdate = true;

    this.uniforms = {
      uState: { value: this.stateTex },
      uTexWidth: { value: w },
      uProject: { value: this.project ? 1 : 0 },
      uRadius: { value: radius },
      uColor: { value: new THREE.Color(0x111111) },
    };

    // Triangles within one fragment: indexed by node, colours per node (positions: the texture).
    const mg = new THREE.BufferGeometry();
    this.colAttr = new THREE.BufferAttribute(new Uint8Array(3 * n), 3, true).setUsage(THREE.DynamicDrawUsage);
    this.lod = this.debug.nolod ? null : buildCoarse(topo);
    this.lodLevel = 0; // 0: fine triangles, 1 and 2: the coarse levels
    const coarseTriangles = this.lod ? this.lod.levels.reduce((sum, l) => sum + l.tc, 0) : 0;
    this.indexAttr = new THREE.BufferAttribute(new Uint32Array(3 * (t + coarseTriangles)), 1)
      .setUsage(THREE.DynamicDrawUsage);
    mg.setAttribute('fcolor', this.colAttr);
    mg.setIndex(this.indexAttr);
    const common = { glslVersion: THREE.GLSL3, uniforms: this.uniforms, side: this.debug.front ? THREE.FrontSide : THREE.DoubleSide,
      polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1 };
    this.main = new THREE.Mesh(mg, new THREE.ShaderMaterial({ ...common, vertexShader: MAIN_VERT, fragmentShader: MAIN_FRAG }));
    this.main.frustumCulled = false;

    // Triangles spanning fragments: 3 corner tiles of 4 vertices and 2 triangles each, filled
    // when the fragments change; the buffers grow (doubling) with the number of such triangles.
    this.circum = circumcentres(topo);
    this.splitCapacity = 0;
    this.splitMaterial = new THREE.ShaderMaterial({
      glslVersion: THREE.GLSL3, uniforms: this.uniforms, vertexShader: SPLIT_VERT, fragmentShader: MAIN_FRAG,
      side: THREE.DoubleSide, polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
    });
    this.split = new THREE.Mesh(new THREE.BufferGeometry(), this.splitMaterial);
    this.split.frustumCulled = false;
    this.growSplit(Math.min(t, 1024));

    // Cracks: room for every bond, filled in the order the bonds break.
    this.crackPos = new Float32Array(6 * b);
    this.crackNodes = new Float32Array(4 * b);
    const cg = new THREE.BufferGeometry();
    this.crackPosAttr = new THREE.BufferAttribute(this.crackPos, 3).setUsage(THREE.DynamicDrawUsage);
    this.crackNodesAttr = new THREE.BufferAttribute(this.crackNodes, 2).setUsage(THREE.DynamicDrawUsage);
    cg.setAttribute('position', this.crackPosAttr);
    cg.setAttribute('bondNodes', this.crackNodesAttr);
    // Which cracks are drawn: all, or (with the coarse level of detail) those between fragments.
    this.crackIndex = new THREE.BufferAttribute(new Uint32Array(Math.max(2, 2 * b)), 1).setUsage(THREE.DynamicDrawUsage);
    cg.setIndex(this.crackIndex);
    this.crackCount = 0;
    this.crackIndexFlushed = 0;
    this.crackBoundaryOnly = false;
    // Damage per node (share of its bonds broken) darkens its colour.
    this.degree = new Uint16Array(n);
    this.brokenDegree = new Uint16Array(n);
    for (let k = 0; k < 2 * b; k++) this.degree[topo.bonds[k]]++;
    this.baseCol = new Uint8Array(3 * n);
    cg.setDrawRange(0, 0);
    this.crackLines = new THREE.LineSegments(cg, new THREE.ShaderMaterial({
      glslVersion: THREE.GLSL3, uniforms: this.uniforms, vertexShader: CRACK_VERT, fragmentShader: CRACK_FRAG,
    }));
    this.crackLines.frustumCulled = false;
    this.nCracks = 0;
    this.crackFlushedFrom = 0;

    this.scene.add(this.main, this.split, this.crackLines);
    this.fragIds = new Uint32Array(n); // one fragment (id 0) until told otherwise
    this.setFragments(this.fragIds, 0);
    this.setProject(this.project);
    if (!this.userMoved) this.frameCamera(radius);
    this.dirty = true;
  }

  frameCamera(r) {
    const dir = this.camera.position.clone().sub(this.controls.target).normalize();
    this.camera.position.copy(this.controls.target).addScaledVector(dir, 3.9 * r);
    this.camera.near = 0.01 * r;
    this.camera.far = 1000 * r;
    this.camera.updateProjectionMatrix();
    this.programmatic = true;
    this.controls.update();
    this.programmatic = false;
    this.dirty = true;
  }

  /** Draws the crack of each newly broken bond (indices into the bond list). */
  addBroken(indices) {
    const topo = this.topo;
    const P = topo.positions;
    for (let q = 0; q < indices.length; q++) {
      const bi = indices[q];
      const i = topo.bonds[2 * bi], j = topo.bonds[2 * bi + 1];
      const o = 6 * this.nCracks;
      for (let d = 0; d < 3; d++) {
        const mid = 0.5 * (P[3 * i + d] + P[3 * j + d]);
        this.crackPos[o + d] = topo.cracks[6 * bi + d] - mid;
        this.crackPos[o + 3 + d] = topo.cracks[6 * bi + 3 + d] - mid;
      }
      const on = 4 * this.nCracks;
      this.crackNodes[on] = i; this.crackNodes[on + 1] = j;
      this.crackNodes[on + 2] = i; this.crackNodes[on + 3] = j;
      if (!this.crackBoundaryOnly || this.fragIds[i] !== this.fragIds[j]) {
        this.crackIndex.array[this.crackCount++] = 2 * this.nCracks;
        this.crackIndex.array[this.crackCount++] = 2 * this.nCracks + 1;
      }
      this.nCracks++;
      if (this.fragIds[i] === this.fragIds[j]) {
        this.brokenDegree[i]++;
        this.brokenDegree[j]++;
        this.shadeNode(i);
        this.shadeNode(j);
      }
    }
    if (indices.length) {
      this.colAttr.needsUpdate = true;
      this.dirty = true;
    }
  }

  /** Forgets every crack (a replay stepping back in time draws the earlier ones again). */
  resetBroken() {
    if (!this.topo) return;
    this.nCracks = 0;
    this.crackCount = 0;
    this.crackFlushedFrom = 0;
    this.crackIndexFlushed = 0;
    this.brokenDegree.fill(0);
    this.dirty = true;
  }

  /** Node colour: its fragment's colour, darkened by its damage (broken bonds inside its fragment). */
  shadeNode(i) {
    const f = 1 - 0.4 * this.brokenDegree[i] / Math.max(1, this.degree[i]);
    const col = this.colAttr.array, base = this.baseCol;
    col[3 * i] = base[3 * i] * f; col[3 * i + 1] = base[3 * i + 1] * f; col[3 * i + 2] = base[3 * i + 2] * f;
  }

  /** Rebuilds the list of drawn cracks (after a fragment change or a level-of-detail switch). */
  rebuildCrackIndex() {
    const idx = this.crackIndex.array, ids = this.fragIds, cn = this.crackNodes;
    let m = 0;
    for (let k = 0; k < this.nCracks; k++) {
      if (this.crackBoundaryOnly && ids[cn[4 * k]] === ids[cn[4 * k + 1]]) continue;
      idx[m++] = 2 * k; idx[m++] = 2 * k + 1;
    }
    this.crackCount = m;
    this.crackIndexFlushed = 0;
    this.dirty = true;
  }

  /** Uploads the cracks appended since the last render (only that range). */
  flushCracks() {
    if (this.nCracks !== this.crackFlushedFrom) {
      const a = this.crackFlushedFrom, c = this.nCracks - a;
      this.crackPosAttr.addUpdateRange(6 * a, 6 * c);
      this.crackPosAttr.needsUpdate = true;
      this.crackNodesAttr.addUpdateRange(4 * a, 4 * c);
      this.crackNodesAttr.needsUpdate = true;
      this.crackFlushedFrom = this.nCracks;
    }
    if (this.crackCount !== this.crackIndexFlushed || this.crackIndexFlushed === 0) {
      const a = this.crackIndexFlushed;
      this.crackIndex.addUpdateRange(a, Math.max(1, this.crackCount - a));
      this.crackIndex.needsUpdate = true;
      this.crackIndexFlushed = this.crackCount;
    }
    this.crackLines.geometry.setDrawRange(0, this.crackCount);
  }

  /**
   * Fragment id of every node and the id of the largest fragment (drawn grey): recolours the
   * nodes and re-sorts the triangles into whole ones (indexed) and split ones.
   */
  setFragments(ids, largestId) {
    const topo = this.topo;
    const n = topo.n, t = topo.t;
    const pb = this.paletteBytes;
    const grey = 3 * PALETTE.length;
    // Damage counts the broken bonds inside a fragment (those between fragments are its border).
    const bd = this.brokenDegree, cn = this.crackNodes;
    bd.fill(0);
    for (let k = 0; k < this.nCracks; k++) {
      const i = cn[4 * k], j = cn[4 * k + 1];
      if (ids[i] === ids[j]) { bd[i]++; bd[j]++; }
    }
    for (let i = 0; i < n; i++) {
      const id = ids[i];
      const k = id === largestId ? grey : 3 * paletteIndex(id);
      this.baseCol[3 * i] = pb[k]; this.baseCol[3 * i + 1] = pb[k + 1]; this.baseCol[3 * i + 2] = pb[k + 2];
      this.shadeNode(i);
    }
    if (ids !== this.fragIds) this.fragIds.set(ids);
    if (this.crackBoundaryOnly) this.rebuildCrackIndex();
    const nSplit = this.buildIndex(ids);
    this.colAttr.needsUpdate = true;
    this.fillSplit(ids, nSplit);
    if (this.nSplit > 0 && this.lodLevel === 2) this.updateLod(); // broken: level 2 is off
    this.dirty = true;
  }

  /**
   * The index buffer of the whole triangles: fine ones, or, with a coarse level of detail on,
   * coarse triangles wherever the fine triangles under them lie in a single fragment (level 2
   * falls back to level 1, level 1 to the fine triangles). Returns the number of fine triangles
   * that span fragments.
   */
  buildIndex(ids) {
    const topo = this.topo, T = topo.triangles, t = topo.t;
    const idx = this.indexAttr.array;
    let m = 0, nSplit = 0;
    const lod = this.lod;
    if (lod && this.lodLevel > 0) {
      const [mid, top] = lod.levels;
      const epoch = ++lod.epoch;
      let coarse = 0;
      const emit = (tri, c) => {
        idx[m] = tri[3 * c]; idx[m + 1] = tri[3 * c + 1]; idx[m + 2] = tri[3 * c + 2];
        m += 3;
      };
      // A level-1 triangle is clean when its corners and the fine triangles under it lie in one fragment.
      for (let c = 0; c < mid.tc; c++) {
        const f = ids[mid.tri[3 * c]];
        let clean = ids[mid.tri[3 * c + 1]] === f && ids[mid.tri[3 * c + 2]] === f;
        for (let e = mid.listOff[c]; clean && e < mid.listOff[c + 1]; e++) {
          const k = mid.list[e];
          clean = ids[T[3 * k]] === f && ids[T[3 * k + 1]] === f && ids[T[3 * k + 2]] === f;
        }
        mid.clean[c] = clean ? 1 : 0;
      }
      // A level-1 triangle if clean, else the whole fine triangles under it (each once).
      const drawMid = (c) => {
        if (mid.clean[c]) { emit(mid.tri, c); coarse++; return; }
        for (let e = mid.listOff[c]; e < mid.listOff[c + 1]; e++) {
          const k = mid.list[e];
          if (mid.stamp[k] === epoch) continue;
          mid.stamp[k] = epoch;
          const fa = ids[T[3 * k]];
          if (fa === ids[T[3 * k + 1]] && fa === ids[T[3 * k + 2]]) emit(T, k);
        }
      };
      if (this.lodLevel === 1) {
        for (let c = 0; c < mid.tc; c++) drawMid(c);
      } else {
        // A level-2 triangle where the clean level-1 triangles under it are all of its fragment.
        for (let c = 0; c < top.tc; c++) {
          const f = ids[top.tri[3 * c]];
          let clean = ids[top.tri[3 * c + 1]] === f && ids[top.tri[3 * c + 2]] === f;
          for (let e = top.listOff[c]; clean && e < top.listOff[c + 1]; e++) {
            const q = top.list[e];
            clean = mid.clean[q] === 1 && ids[mid.tri[3 * q]] === f;
          }
          if (clean) { emit(top.tri, c); coarse++; continue; }
          for (let e = top.listOff[c]; e < top.listOff[c + 1]; e++) {
            const q = top.list[e];
            if (top.stamp[q] === epoch) continue;
            top.stamp[q] = epoch;
            drawMid(q);
          }
        }
      }
      for (let k = 0; k < t; k++) {
        const a = ids[T[3 * k]];
        if (a !== ids[T[3 * k + 1]] || a !== ids[T[3 * k + 2]]) nSplit++;
      }
      this.nCoarse = coarse;
    } else {
      for (let k = 0; k < t; k++) {
        const a = T[3 * k], b = T[3 * k + 1], c = T[3 * k + 2];
        const fa = ids[a];
        if (fa === ids[b] && fa === ids[c]) {
          idx[m] = a; idx[m + 1] = b; idx[m + 2] = c;
          m += 3;
        } else {
          nSplit++;
        }
      }
      this.nCoarse = 0;
    }
    this.nWhole = m / 3;
    this.indexAttr.clearUpdateRanges();
    this.indexAttr.addUpdateRange(0, Math.max(1, m));
    this.indexAttr.needsUpdate = true;
    this.main.geometry.setDrawRange(0, this.debug.tri ? 3 * Math.floor(m / 3 * this.debug.tri) : m);
    this.dirty = true;
    return nSplit;
  }

  /**
   * Picks the coarsest level of detail whose triangle edges are under LOD_EDGE_PX on screen (for
   * level 1 that is a fine edge under about 8 pixels). A level's edge is the fine one times the
   * square root of the share of nodes it leaves out; the margin on the way back avoids flicker.
   * Level 2 only while the shell is one piece: once it breaks, the surface around the cracks
   * crumples and the larger flat triangles would pass in front of small fragments and cracks.
   */
  updateLod() {
    const lod = this.lod;
    if (!lod) return;
    const dist = Math.max(1e-6, this.camera.position.distanceTo(this.controls.target) - this.topo.radius);
    const px = lod.bondLength / dist * this.renderer.domElement.height / (2 * Math.tan((this.camera.fov * Math.PI) / 360));
    this.fineEdgePx = px;
    const fits = (level) => {
      const edge = px * Math.sqrt(this.topo.n / lod.levels[level - 1].nodes);
      return edge < (this.lodLevel >= level ? 1.19 * LOD_EDGE_PX : LOD_EDGE_PX);
    };
    const want = this.nSplit === 0 && fits(2) ? 2 : fits(1) ? 1 : 0;
    if (want === this.lodLevel) return;
    const wasCoarse = this.lodLevel > 0;
    this.lodLevel = want;
    this.buildIndex(this.fragIds);
    if (wasCoarse !== want > 0) {
      // Every crack as a 1-pixel line would be noise at this size (the damage shading shows it):
      // draw the ones between fragments.
      this.crackBoundaryOnly = want > 0;
      this.rebuildCrackIndex();
    }
  }

  /** (Re)allocates the split-triangle buffers for `cap` triangles. */
  growSplit(cap) {
    const old = this.split.geometry;
    const g = new THREE.BufferGeometry();
    this.splitOffset = new THREE.BufferAttribute(new Float32Array(36 * cap), 3).setUsage(THREE.DynamicDrawUsage);
    this.splitNode = new THREE.BufferAttribute(new Float32Array(12 * cap), 1).setUsage(THREE.DynamicDrawUsage);
    this.splitColor = new THREE.BufferAttribute(new Uint8Array(36 * cap), 3, true).setUsage(THREE.DynamicDrawUsage);
    this.splitIndex = new THREE.BufferAttribute(new Uint32Array(18 * cap), 1).setUsage(THREE.DynamicDrawUsage);
    g.setAttribute('position', this.splitOffset);
    g.setAttribute('node', this.splitNode);
    g.setAttribute('fcolor', this.splitColor);
    g.setIndex(this.splitIndex);
    g.setDrawRange(0, 0);
    this.split.geometry = g;
    old.dispose();
    this.splitCapacity = cap;
  }

  /** Cuts every triangle spanning fragments into its corner tiles. */
  fillSplit(ids, nSplit) {
    const topo = this.topo;
    if (nSplit > this.splitCapacity) {
      let cap = this.splitCapacity || 1024;
      while (cap < nSplit) cap *= 2;
      this.growSplit(Math.min(cap, topo.t));
    }
    const tri = topo.triangles, P = topo.positions, C = this.circum, col = this.colAttr.array;
    const off = this.splitOffset.array, nodeA = this.splitNode.array, sc = this.splitColor.array, si = this.splitIndex.array;
    let s = 0;
    for (let k = 0; k < topo.t; k++) {
      const a = tri[3 * k], b = tri[3 * k + 1], c = tri[3 * k + 2];
      const fa = ids[a];
      if (fa === ids[b] && fa === ids[c]) continue;
      const v = 12 * s;
      for (let q = 0; q < 3; q++) {
        const me = q === 0 ? a : q === 1 ? b : c;
        const next = q === 0 ? b : q === 1 ? c : a;
        const prev = q === 0 ? c : q === 1 ? a : b;
        const base = v + 4 * q;
        for (let d = 0; d < 3; d++) {
          const pm = P[3 * me + d];
          off[3 * base + d] = 0;
          off[3 * (base + 1) + d] = 0.5 * (P[3 * next + d] - pm);
          off[3 * (base + 2) + d] = C[3 * k + d] - pm;
          off[3 * (base + 3) + d] = 0.5 * (P[3 * prev + d] - pm);
        }
        for (let r = 0; r < 4; r++) {
          nodeA[base + r] = me;
          sc[3 * (base + r)] = col[3 * me];
          sc[3 * (base + r) + 1] = col[3 * me + 1];
          sc[3 * (base + r) + 2] = col[3 * me + 2];
        }
        const o = 18 * s + 6 * q;
        si[o] = base; si[o + 1] = base + 1; si[o + 2] = base + 2;
        si[o + 3] = base; si[o + 4] = base + 2; si[o + 5] = base + 3;
      }
      s++;
    }
    this.nSplit = s;
    this.updateCulling();
    if (s) {
      for (const [attr, per] of [[this.splitOffset, 36], [this.splitNode, 12], [this.splitColor, 36], [this.splitIndex, 18]]) {
        attr.clearUpdateRanges();
        attr.addUpdateRange(0, per * s);
        attr.needsUpdate = true;
      }
    }
    this.split.geometry.setDrawRange(0, 18 * s);
  }

  /** Current positions (Float32Array, 3N); copied into the texture at the next render. */
  setPositions(p) {
    this.pendingPositions = p;
    this.dirty = true;
  }

  setProject(on) {
    this.project = on;
    if (this.uniforms) {
      this.uniforms.uProject.value = on ? 1 : 0;
      this.uniforms.uColor.value.set(on ? 0x000000 : 0x2a2f36);
      this.split.visible = !this.debug.noshell;
      this.updateCulling();
      this.main.visible = !this.debug.noshell;
      this.crackLines.visible = !this.debug.nocracks;
      if (this.follow && !this.userMoved) {
        this.frameCamera(on ? this.topo.radius : Math.max(this.meanRadius, this.topo.radius));
      }
    }
    this.dirty = true;
  }

  /**
   * Back faces of the whole triangles are culled wherever the surface is closed: on the sphere
   * (the projected view) and while the shell is one piece (no triangle spans fragments). Only a
   * broken shell in the real view shows insides. SwiftShader rasterises a hidden back face at
   * about the cost of a visible one, so this halves the frame time of an intact shell.
   */
  updateCulling() {
    this.backFacesCulled = this.project || this.debug.front || this.nSplit === 0;
    this.main.material.side = this.backFacesCulled ? THREE.FrontSide : THREE.DoubleSide;
  }

  /** Renders now and reads the drawing buffer back (RGBA rows, bottom row first; for tests). */
  pixels() {
    this.render(true);
    const gl = this.renderer.getContext();
    const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    const data = new Uint8Array(4 * w * h);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, data);
    return { width: w, height: h, data };
  }

  /** Renders if anything changed (or always when `force`). */
  render(force) {
    if (!this.dirty && !force) return false;
    const t0 = performance.now();
    if (this.topo) {
      const p = this.pendingPositions;
      if (p) {
        this.stateData.set(p);
        this.stateTex.needsUpdate = true;
        this.pendingPositions = null;
        this.meanRadius = meanDistance(p);
        if (this.follow && !this.project && this.meanRadius > 0) {
          const r = Math.max(this.meanRadius, this.topo.radius);
          const dist = this.camera.position.distanceTo(this.controls.target);
          if (3.9 * r > dist * 1.02) this.frameCamera(r);
        }
      }
      this.flushCracks();
      this.updateLod();
    }
    this.renderer.render(this.scene, this.camera);
    this.dirty = false;
    this.renders++;
    this.lastRenderMs = performance.now() - t0;
    return true;
  }
}
