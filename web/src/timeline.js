// A timeline of one motion on a <canvas>: the frame axis, the matched segment
// (start_frame..end_frame, inclusive) as a band, and the frame on screen as a cursor. A click
// reports the frame under the pointer so the page can seek there.

import { prepareCanvas } from './canvas.js';

export class Timeline {
  constructor(canvas, { color = '#c0392b', onSeek } = {}) {
    this.canvas = canvas;
    this.color = color;
    this.frames = 0;
    this.segment = null;
    this.frame = -1;
    canvas.addEventListener('click', (event) => {
      if (!this.frames || !onSeek) return;
      const rect = canvas.getBoundingClientRect();
      const t = (event.clientX - rect.left - this.pad()) / (rect.width - 2 * this.pad());
      onSeek(Math.max(0, Math.min(this.frames - 1, Math.round(t * (this.frames - 1)))));
    });
    new ResizeObserver(() => this.draw()).observe(canvas);
  }

  pad() {
    return 10;
  }

  // frames: the motion's frame count; segment: [start, end] or null.
  set(frames, segment) {
    this.frames = frames;
    this.segment = segment;
    this.frame = -1;
    this.draw();
  }

  setFrame(frame) {
    if (frame === this.frame) return;
    this.frame = frame;
    this.draw();
  }

  clear() {
    this.set(0, null);
  }

  draw() {
    const canvas = this.canvas;
    const prepared = prepareCanvas(canvas);
    if (!prepared) return;
    const { g, width, height } = prepared;
    if (!this.frames) return;
    const pad = this.pad();
    const span = width - 2 * pad;
    const last = Math.max(this.frames - 1, 1);
    const x = (frame) => pad + (frame / last) * span;
    const trackTop = 6;
    const trackHeight = 12;

    g.fillStyle = '#e3e6eb';
    g.fillRect(pad, trackTop, span, trackHeight);
    if (this.segment) {
      const [start, end] = this.segment;
      g.fillStyle = this.color;
      g.globalAlpha = 0.35;
      g.fillRect(x(start), trackTop, Math.max(x(end) - x(start), 2), trackHeight);
      g.globalAlpha = 1;
      g.strokeStyle = this.color;
      g.lineWidth = 1.5;
      g.strokeRect(x(start), trackTop, Math.max(x(end) - x(start), 2), trackHeight);
    }

    // Ticks at a round step that leaves about 60 px between labels.
    g.fillStyle = '#5b6270';
    g.strokeStyle = '#9aa1ad';
    g.font = '10px system-ui, sans-serif';
    g.textAlign = 'center';
    g.textBaseline = 'top';
    const steps = [1, 2, 5, 10, 20, 25, 50, 100, 200, 250, 500, 1000, 2000, 5000, 10000];
    const step = steps.find((s) => (s / last) * span >= 60) || last;
    g.lineWidth = 1;
    for (let f = 0; f <= last; f += step) {
      g.beginPath();
      g.moveTo(x(f), trackTop + trackHeight);
      g.lineTo(x(f), trackTop + trackHeight + 4);
      g.stroke();
      g.fillText(String(f), x(f), trackTop + trackHeight + 5);
    }

    if (this.frame >= 0) {
      g.strokeStyle = '#111';
      g.lineWidth = 2;
      g.beginPath();
      g.moveTo(x(this.frame), 2);
      g.lineTo(x(this.frame), trackTop + trackHeight + 4);
      g.stroke();
    }
  }
}
