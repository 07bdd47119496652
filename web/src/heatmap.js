// The local cost / similarity matrix of a comparison as a heat map on a <canvas>, with the
// alignment path drawn over it and the current path point marked. Rows are query frames (top
// to bottom), columns match frames (left to right), both drawn to scale in frames: a matrix
// over keypoints or pooled cells has cell i cover the frames from row_frames[i] up to the next
// entry, so the picture lines up with the timelines and the path is drawn at its own frames.
// Colours: bright = alike for both kinds (a distance matrix is flipped), so the path runs
// along the bright valley either way.

import { prepareCanvas } from './canvas.js';

const kViridis = [
  [0.0, [68, 1, 84]],
  [0.25, [59, 82, 139]],
  [0.5, [33, 145, 140]],
  [0.75, [94, 201, 98]],
  [1.0, [253, 231, 37]],
];

export function colormap(t) {
  const x = Math.max(0, Math.min(1, t));
  for (let i = 1; i < kViridis.length; i++) {
    const [t1, c1] = kViridis[i];
    if (x <= t1) {
      const [t0, c0] = kViridis[i - 1];
      const u = (x - t0) / (t1 - t0);
      return c0.map((c, k) => Math.round(c + (c1[k] - c) * u));
    }
  }
  return kViridis[kViridis.length - 1][1];
}

// Index of the last entry of the ascending list starts that is <= frame (0 when before all).
export function cellOf(starts, frame) {
  let lo = 0, hi = starts.length - 1, found = 0;
  while (lo <= hi) {
    const mid = (lo + hi) >> 1;
    if (starts[mid] <= frame) {
      found = mid;
      lo = mid + 1;
    } else {
      hi = mid - 1;
    }
  }
  return found;
}

function evenStarts(cells, frames, first = 0) {
  return Array.from({ length: cells }, (_, i) => first + Math.floor((i * frames) / cells));
}

export class HeatMap {
  constructor(canvas, { onSeek } = {}) {
    this.canvas = canvas;
    this.onSeek = onSeek;
    this.clear();
    canvas.addEventListener('click', (event) => this.click(event));
    new ResizeObserver(() => this.draw()).observe(canvas);
  }

  clear() {
    this.matrix = null;
    this.path = [];
    this.index = -1;
    this.colours = null;
    this.background = null;
    this.plot = { x: 0, y: 0, w: 0, h: 0 };
    this.draw();
  }

  // matrix: the "matrix" object of POST /api/compare; path: [[qframe, mframe], ...].
  set(matrix, path) {
    const { rows, cols } = matrix;
    this.matrix = matrix;
    this.path = path || [];
    this.index = -1;
    // The frames the rows and columns cover: [first, first + count).
    this.rowFirst = matrix.first_query_frame ?? matrix.row_frames?.[0] ?? 0;
    this.rowCount = Math.max(matrix.query_frames || rows, 1);
    this.colFirst = 0;
    this.colCount = Math.max(matrix.match_frames || cols, 1);
    this.rowStarts = matrix.row_frames?.length === rows ? matrix.row_frames
      : evenStarts(rows, this.rowCount, this.rowFirst);
    this.colStarts = matrix.col_frames?.length === cols ? matrix.col_frames
      : evenStarts(cols, this.colCount, this.colFirst);

    let min = Number.isFinite(matrix.min) ? matrix.min : Infinity;
    let max = Number.isFinite(matrix.max) ? matrix.max : -Infinity;
    if (!Number.isFinite(min) || !Number.isFinite(max)) {
      for (const v of matrix.values) {
        if (Number.isFinite(v)) {
          min = Math.min(min, v);
          max = Math.max(max, v);
        }
      }
    }
    const range = max - min || 1;
    const flip = matrix.kind === 'distance';
    this.colours = new Uint8ClampedArray(rows * cols * 3);
    for (let i = 0; i < rows * cols; i++) {
      const v = matrix.values[i];
      const rgb = v === null || !Number.isFinite(v) ? [200, 200, 200]
        : colormap(flip ? 1 - (v - min) / range : (v - min) / range);
      this.colours.set(rgb, i * 3);
    }
    this.background = null;
    this.draw();
  }

  setIndex(index) {
    if (index === this.index) return;
    this.index = index;
    this.draw();
  }

  // The matrix at plot size, one lookup per pixel; redone only when the plot's size changes.
  paintBackground(w, h) {
    const { cols } = this.matrix;
    const image = document.createElement('canvas');
    image.width = w;
    image.height = h;
    const g = image.getContext('2d');
    const data = g.createImageData(w, h);
    const colOf = Array.from({ length: w }, (_, x) =>
      cellOf(this.colStarts, this.colFirst + ((x + 0.5) / w) * this.colCount));
    for (let y = 0; y < h; y++) {
      const row = cellOf(this.rowStarts, this.rowFirst + ((y + 0.5) / h) * this.rowCount);
      for (let x = 0; x < w; x++) {
        const c = (row * cols + colOf[x]) * 3;
        const o = (y * w + x) * 4;
        data.data[o] = this.colours[c];
        data.data[o + 1] = this.colours[c + 1];
        data.data[o + 2] = this.colours[c + 2];
        data.data[o + 3] = 255;
      }
    }
    g.putImageData(data, 0, 0);
    this.background = image;
  }

  // Plot coordinates of a query / match frame (the middle of the frame).
  x(frame) {
    return this.plot.x + ((frame - this.colFirst + 0.5) / this.colCount) * this.plot.w;
  }

  y(frame) {
    return this.plot.y + ((frame - this.rowFirst + 0.5) / this.rowCount) * this.plot.h;
  }

  draw() {
    const canvas = this.canvas;
    const prepared = prepareCanvas(canvas);
    if (!prepared) return;
    const { g, width, height, ratio } = prepared;
    if (!this.matrix || !this.colours) return;
    const left = 40, top = 8, right = 8, bottom = 30;
    const plot = { x: left, y: top, w: width - left - right, h: height - top - bottom };
    if (plot.w < 4 || plot.h < 4) return;
    this.plot = plot;
    const pw = Math.round(plot.w * ratio), ph = Math.round(plot.h * ratio);
    if (!this.background || this.background.width !== pw || this.background.height !== ph) {
      this.paintBackground(pw, ph);
    }
    g.drawImage(this.background, plot.x, plot.y, plot.w, plot.h);
    g.strokeStyle = '#5b6270';
    g.lineWidth = 1;
    g.strokeRect(plot.x - 0.5, plot.y - 0.5, plot.w + 1, plot.h + 1);

    if (this.path.length) {
      // A dark halo under a white line keeps the path visible on bright and dark cells alike.
      for (const [style, widthPx] of [['rgba(0,0,0,0.55)', 3.5], ['#ffffff', 1.5]]) {
        g.strokeStyle = style;
        g.lineWidth = widthPx;
        g.beginPath();
        this.path.forEach(([q, m], k) => {
          if (k === 0) g.moveTo(this.x(m), this.y(q));
          else g.lineTo(this.x(m), this.y(q));
        });
        g.stroke();
      }
      if (this.index >= 0 && this.index < this.path.length) {
        const [q, m] = this.path[this.index];
        g.fillStyle = '#e74c3c';
        g.strokeStyle = '#fff';
        g.lineWidth = 2;
        g.beginPath();
        g.arc(this.x(m), this.y(q), 5, 0, Math.PI * 2);
        g.fill();
        g.stroke();
      }
    }

    g.fillStyle = '#3a404b';
    g.font = '11px system-ui, sans-serif';
    g.textAlign = 'center';
    g.textBaseline = 'top';
    const rowLast = this.rowFirst + this.rowCount - 1;
    const colLast = this.colFirst + this.colCount - 1;
    g.fillText(`match frames ${this.colFirst}–${colLast} →`, plot.x + plot.w / 2,
      plot.y + plot.h + 8);
    g.save();
    g.translate(plot.x - 22, plot.y + plot.h / 2);
    g.rotate(-Math.PI / 2);
    g.fillText(`← query frames ${this.rowFirst}–${rowLast}`, 0, 0);
    g.restore();
  }

  // A click seeks to the path point nearest to the clicked spot.
  click(event) {
    if (!this.path.length || !this.onSeek || !this.plot.w) return;
    const rect = this.canvas.getBoundingClientRect();
    const px = event.clientX - rect.left, py = event.clientY - rect.top;
    let best = 0, bestDistance = Infinity;
    this.path.forEach(([q, m], k) => {
      const d = (this.x(m) - px) ** 2 + (this.y(q) - py) ** 2;
      if (d < bestDistance) {
        bestDistance = d;
        best = k;
      }
    });
    this.onSeek(best);
  }
}
