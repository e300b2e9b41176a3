// Live traces: the last seconds of a few signals in a uPlot chart, redrawn a few
// times a second (the data arrive at the state rate).
import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';

const COLOURS = ['#2d6cdf', '#e0572a', '#1e8e3e', '#9b45c9', '#c99a14', '#17a2b8', '#d63384', '#6c757d', '#20c997', '#fd7e14', '#6610f2', '#198754'];

export class Trace {
  constructor(el, seconds = 10) {
    this.el = el;
    this.seconds = seconds;
    this.names = [];
    this.t = [];
    this.cols = [];
    this.plot = null;
    this.dirty = false;
    setInterval(() => this.redraw(), 100);
  }

  /** Sets the signal names (rebuilds the chart when they change). */
  setNames(names) {
    if (names.join('|') === this.names.join('|')) return;
    this.names = names;
    this.t = [];
    this.cols = names.map(() => []);
    if (this.plot) this.plot.destroy();
    const width = Math.max(240, this.el.clientWidth || 400);
    this.plot = new uPlot(
      {
        width,
        height: 170,
        legend: { show: names.length <= 12 },
        scales: { x: { time: false } },
        axes: [{ label: 's' }, {}],
        series: [{}, ...names.map((n, i) => ({ label: n, stroke: COLOURS[i % COLOURS.length], width: 1.5, spanGaps: false }))],
      },
      [[], ...names.map(() => [])],
      this.el,
    );
  }

  /** Appends one sample at time `t` (s). */
  push(t, values) {
    if (!this.plot || values.length !== this.names.length) return;
    if (this.t.length && t < this.t[this.t.length - 1]) {
      this.t = [];
      this.cols = this.names.map(() => []);
    }
    this.t.push(t);
    values.forEach((v, i) => this.cols[i].push(v === null ? null : v));
    while (this.t.length && this.t[0] < t - this.seconds) {
      this.t.shift();
      this.cols.forEach((c) => c.shift());
    }
    this.dirty = true;
  }

  redraw() {
    if (!this.dirty || !this.plot) return;
    this.dirty = false;
    this.plot.setData([this.t, ...this.cols]);
  }
}
