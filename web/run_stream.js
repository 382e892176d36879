// The WebSocket stream of one run (GET /api/runs/{id}/stream, docs/protocol.md): at most one
// open at a time; a closed or replaced stream calls nothing any more.

import { COMPACT_QUERY } from './protocol.js';

export class RunStream {
  constructor() { this.socket = null; }

  /**
   * Opens the stream of run `id` at `fps` frames per second, closing the one before: text
   * messages go to `onText` (parsed), binary ones to `onBinary`, a close to `onClose(code)`.
   * `onError` gets what a handler threw.
   */
  open(id, fps, { onText, onBinary, onClose, onError }) {
    this.close();
    const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
    const sock = new WebSocket(`${proto}//${location.host}/api/runs/${encodeURIComponent(id)}/stream?fps=${fps}&${COMPACT_QUERY}`);
    sock.binaryType = 'arraybuffer';
    this.socket = sock;
    sock.onmessage = (ev) => {
      if (sock !== this.socket) return;
      try {
        if (typeof ev.data === 'string') onText(JSON.parse(ev.data));
        else onBinary(ev.data);
      } catch (e) {
        onError(e);
      }
    };
    sock.onclose = (ev) => {
      if (sock !== this.socket) return;
      this.socket = null;
      onClose(ev.code);
    };
  }

  close() {
    const sock = this.socket;
    if (!sock) return;
    sock.onclose = null;
    sock.onmessage = null;
    sock.close();
    this.socket = null;
  }
}
