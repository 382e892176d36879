// The plate of a plate throw (the topology's plate block, docs/protocol.md): a translucent
// square with a grid in the plane the shell is thrown at, placed in the nodes' coordinates, so
// the nodes in contact touch it. While a plate is shown the scene is turned so that its normal
// points up on screen (the shell falls down onto it); without one the scene keeps its
// orientation. Hidden in the projected view, where the nodes sit on the initial sphere.

import * as THREE from 'three';

const FILL = 0x7890aa; // the recordings' plate colour (server/record)
const LINES = 0x5b6f88;
const GRID_DIVISIONS = 16;
const UP = new THREE.Vector3(0, 1, 0);
const PLANE_NORMAL = new THREE.Vector3(0, 0, 1); // of THREE.PlaneGeometry

export class PlateView {
  /** `view`: the ShellView whose scene shows the plate. */
  constructor(view) {
    this.view = view;
    this.group = null;
    this.plate = null;
    this.projected = false;
    this.hidden = false; // for the test: the same scene without the plate
  }

  /** Shows `plate` ({centre, normal, halfWidth} of parseTopology) or, if null, none. */
  set(plate) {
    this.clear();
    if (!plate) return;
    this.plate = plate;
    const side = 2 * plate.halfWidth;
    const fill = new THREE.Mesh(
      new THREE.PlaneGeometry(side, side),
      new THREE.MeshBasicMaterial({ color: FILL, transparent: true, opacity: 0.35, side: THREE.DoubleSide, depthWrite: false }),
    );
    const grid = new THREE.GridHelper(side, GRID_DIVISIONS, LINES, LINES);
    grid.material.transparent = true;
    grid.material.opacity = 0.6;
    grid.rotation.x = Math.PI / 2; // GridHelper lies in x-z (normal +y); the plane's square in x-y
    const normal = new THREE.Vector3(...plate.normal);
    this.group = new THREE.Group();
    this.group.name = 'plate';
    this.group.add(fill, grid);
    this.group.quaternion.setFromUnitVectors(PLANE_NORMAL, normal);
    this.group.position.set(...plate.centre);
    this.group.renderOrder = 1; // after the opaque shell
    this.view.scene.add(this.group);
    this.view.scene.quaternion.setFromUnitVectors(normal, UP);
    this.fill = fill;
    this.updateVisibility();
  }

  /** Removes the plate and turns the scene back. */
  clear() {
    if (this.group) {
      this.view.scene.remove(this.group);
      this.group.traverse((o) => { o.geometry?.dispose(); o.material?.dispose(); });
    }
    this.group = this.fill = this.plate = null;
    this.view.scene.quaternion.identity();
    this.view.dirty = true;
  }

  setProjected(on) {
    this.projected = on;
    this.updateVisibility();
  }

  setHidden(on) {
    this.hidden = on;
    this.updateVisibility();
  }

  updateVisibility() {
    if (this.group) this.group.visible = !this.projected && !this.hidden;
    this.view.dirty = true;
  }

  /**
   * For the test hook: whether a plate is drawn, the corners of its square in the nodes'
   * coordinates (relative to the scene), and the screen height (canvas pixels from the top) of
   * its centre and of the shell's start centre.
   */
  describe() {
    if (!this.group) return { shown: false, corners: [] };
    this.view.scene.updateMatrixWorld();
    const pos = this.fill.geometry.getAttribute('position');
    const toScene = this.fill.matrixWorld.clone().premultiply(this.view.scene.matrixWorld.clone().invert());
    const corners = [];
    for (let k = 0; k < pos.count; k++) {
      corners.push(new THREE.Vector3().fromBufferAttribute(pos, k).applyMatrix4(toScene).toArray());
    }
    const h = this.view.renderer.domElement.height;
    const screenY = (p) => (1 - new THREE.Vector3(...p).applyMatrix4(this.view.scene.matrixWorld).project(this.view.camera).y) / 2 * h;
    return {
      shown: this.group.visible && this.group.parent === this.view.scene,
      corners,
      normal: this.plate.normal,
      halfWidth: this.plate.halfWidth,
      centreScreenY: screenY(this.plate.centre),
      shellScreenY: screenY([0, 0, 0]),
    };
  }
}
