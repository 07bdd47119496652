// The local cost / cosine matrix of a comparison as a heat map on a <canvas>, with the alignment
// path drawn over it and the current path point marked. Rows are query frames (top to bottom),
// columns match frames (left to right). The server pools large matrices, so each row and
// column stands for a run of frames starting at row_frames[i] / col_frames[j]; path points are
// mapped to cells through those lists. Colours: bright = alike, for both kinds (a distance
// matrix is flipped), so the path runs along the bright valley either way.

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
    this.matrix = null;
    this.path = [];
    this.cells = [];
    this.index = -1;
    this.image = null;
    this.plot = { x: 0, y: 0, w: 0, h: 0 };
    canvas.addEventListener('click', (event) => this.click(event));
    new ResizeObserver(() => this.draw()).observe(canvas);
  }

  clear() {
    this.matrix = null;
    this.path = [];
    this.cells = [];
    this.index = -1;
    this.image = null;
    this.draw();
  }

  // matrix: the "matrix" object of POST /api/compare; path: [[qframe, mframe], ...].
  set(matrix, path) {
    this.matrix = matrix;
    this.path = path || [];
    const { rows, cols } = matrix;
    const rowStarts = matrix.row_frames?.length === rows ? matrix.row_frames
      : evenStarts(rows, matrix.query_frames || rows);
    const colStarts = matrix.col_frames?.length === cols ? matrix.col_frames
      : evenStarts(cols, matrix.match_frames || cols);
    this.cells = this.path.map(([q, m]) => [cellOf(rowStarts, q), cellOf(colStarts, m)]);

    // One pixel per cell; drawImage scales it up without smoothing.
    const image = document.createElement('canvas');
    image.width = cols;
    image.height = rows;
    const g = image.getContext('2d');
    const data = g.createImageData(cols, rows);
    const values = matrix.values;
    let min = Number.isFinite(matrix.min) ? matrix.min : Infinity;
    let max = Number.isFinite(matrix.max) ? matrix.max : -Infinity;
    if (!Number.isFinite(min) || !Number.isFinite(max)) {
      for (const v of values) {
        if (Number.isFinite(v)) {
          min = Math.min(min, v);
          max = Math.max(max, v);
        }
      }
    }
    const range = max - min || 1;
    const flip = matrix.kind === 'distance';
    for (let i = 0; i < rows * cols; i++) {
      const v = values[i];
      const o = i * 4;
      if (v === null || !Number.isFinite(v)) {
        data.data.set([200, 200, 200, 255], o);
        continue;
      }
      const t = (v - min) / range;
      const [r, gg, b] = colormap(flip ? 1 - t : t);
      data.data[o] = r;
      data.data[o + 1] = gg;
      data.data[o + 2] = b;
      data.data[o + 3] = 255;
    }
    g.putImageData(data, 0, 0);
    this.image = image;
    this.index = -1;
    this.draw();
  }

  setIndex(index) {
    if (index === this.index) return;
    this.index = index;
    this.draw();
  }

  draw() {
    const canvas = this.canvas;
    const ratio = window.devicePixelRatio || 1;
    const width = canvas.clientWidth;
    const height = canvas.clientHeight;
    if (!width || !height) return;
    if (canvas.width !== Math.round(width * ratio)) canvas.width = Math.round(width * ratio);
    if (canvas.height !== Math.round(height * ratio)) canvas.height = Math.round(height * ratio);
    const g = canvas.getContext('2d');
    g.setTransform(ratio, 0, 0, ratio, 0, 0);
    g.clearRect(0, 0, width, height);
    if (!this.matrix || !this.image) return;
    const { rows, cols } = this.matrix;
    const left = 40, top = 8, right = 8, bottom = 30;
    const plot = { x: left, y: top, w: width - left - right, h: height - top - bottom };
    this.plot = plot;
    g.imageSmoothingEnabled = false;
    g.drawImage(this.image, plot.x, plot.y, plot.w, plot.h);
    g.strokeStyle = '#5b6270';
    g.lineWidth = 1;
    g.strokeRect(plot.x - 0.5, plot.y - 0.5, plot.w + 1, plot.h + 1);

    const cx = (col) => plot.x + ((col + 0.5) / cols) * plot.w;
    const cy = (row) => plot.y + ((row + 0.5) / rows) * plot.h;
    if (this.cells.length) {
      // A dark halo under a white line keeps the path visible on bright and dark cells alike.
      for (const [style, widthPx] of [['rgba(0,0,0,0.55)', 3.5], ['#ffffff', 1.5]]) {
        g.strokeStyle = style;
        g.lineWidth = widthPx;
        g.beginPath();
        this.cells.forEach(([row, col], k) => {
          if (k === 0) g.moveTo(cx(col), cy(row));
          else g.lineTo(cx(col), cy(row));
        });
        g.stroke();
      }
      if (this.index >= 0 && this.index < this.cells.length) {
        const [row, col] = this.cells[this.index];
        g.fillStyle = '#e74c3c';
        g.strokeStyle = '#fff';
        g.lineWidth = 2;
        g.beginPath();
        g.arc(cx(col), cy(row), 5, 0, Math.PI * 2);
        g.fill();
        g.stroke();
      }
    }

    g.fillStyle = '#3a404b';
    g.font = '11px system-ui, sans-serif';
    g.textAlign = 'center';
    g.textBaseline = 'top';
    const m = this.matrix;
    const rowFirst = m.row_frames?.[0] ?? 0;
    const colFirst = m.col_frames?.[0] ?? 0;
    const rowLast = rowFirst + (m.query_frames || rows) - 1;
    const colLast = colFirst + (m.match_frames || cols) - 1;
    g.fillText(`match frames ${colFirst}–${colLast} →`, plot.x + plot.w / 2, plot.y + plot.h + 8);
    g.save();
    g.translate(plot.x - 22, plot.y + plot.h / 2);
    g.rotate(-Math.PI / 2);
    g.fillText(`← query frames ${rowFirst}–${rowLast}`, 0, 0);
    g.restore();
  }

  // A click seeks to the path point nearest to the clicked cell.
  click(event) {
    if (!this.cells.length || !this.onSeek) return;
    const rect = this.canvas.getBoundingClientRect();
    const { x, y, w, h } = this.plot;
    const col = ((event.clientX - rect.left - x) / w) * this.matrix.cols - 0.5;
    const row = ((event.clientY - rect.top - y) / h) * this.matrix.rows - 0.5;
    let best = 0, bestDistance = Infinity;
    this.cells.forEach(([r, c], k) => {
      const d = (r - row) ** 2 + (c - col) ** 2;
      if (d < bestDistance) {
        bestDistance = d;
        best = k;
      }
    });
    this.onSeek(best);
  }
}
