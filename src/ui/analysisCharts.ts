/**
 * The Analysis panel's charts, drawn with Chart.js 4 (only the pieces registered here are bundled, in the panel's
 * lazily loaded chunk). Bar charts have one category per stroke; a click anywhere in a stroke's column picks that
 * stroke. Charts are canvases, so the bars' screen rectangles are reported for QA.
 */
import {
  BarController,
  BarElement,
  CategoryScale,
  Chart,
  type ChartConfiguration,
  Legend,
  LinearScale,
  LineController,
  LineElement,
  LogarithmicScale,
  PointElement,
  Title,
  Tooltip,
} from 'chart.js';
import type { BarChartData, BarChartName, SpreadData } from './analysisData';

Chart.register(
  BarController,
  BarElement,
  CategoryScale,
  LinearScale,
  LineController,
  LogarithmicScale,
  LineElement,
  PointElement,
  Legend,
  Title,
  Tooltip,
);

/** A bar's rectangle in client CSS pixels, and what it stands for. */
export interface BarRect {
  chart: BarChartName;
  /** The report field the bar plots (its series' name). */
  series: string;
  strokeId: string;
  curveId: string | null;
  x: number;
  y: number;
  width: number;
  height: number;
  /** Outlined: its stroke's curve is the selected one. */
  highlighted: boolean;
}

/** "Before" in the paper's red-ish, "after" in the vector cursor's green; the deviation's mean and max. */
const SERIES_COLORS = ['#ff6b5e', '#3ddc6f'];
const DEVIATION_COLORS = ['#62b0ff', '#ffb84a'];
const HIGHLIGHT_BORDER = '#ffffff';
const TEXT = '#e8ebf0';
const GRID = '#343b46';

interface BarChartView {
  data: BarChartData;
  chart: Chart<'bar'>;
  canvas: HTMLCanvasElement;
}

export class AnalysisCharts {
  readonly element: HTMLElement;
  private readonly bars = new Map<BarChartName, BarChartView>();
  private spread: Chart<'line'> | null = null;
  private readonly spreadCanvas: HTMLCanvasElement;
  private highlighted: string | null = null;

  /** @param onPick called with the stroke id of a clicked bar. */
  constructor(private readonly onPick: (strokeId: string) => void) {
    this.element = document.createElement('div');
    this.element.className = 'analysis-charts';
    for (const chart of ['dataSize', 'deviation', 'smoothness'] as const) {
      const canvas = this.addCanvas(`analysis-chart-${chart}`, 'Click a bar to select its stroke’s curve');
      this.bars.set(chart, { data: emptyChart(chart), chart: this.createBarChart(canvas, chart), canvas });
    }
    this.spreadCanvas = this.addCanvas(
      'analysis-chart-spread',
      'The spread over the drawing: each stroke’s value, sorted; x is the share of strokes at or below it',
    );
  }

  /** Shows a new report's figures (the charts are kept and updated: no flicker, no new canvases). */
  render(bars: readonly BarChartData[], spread: SpreadData): void {
    for (const data of bars) {
      const view = this.bars.get(data.chart);
      if (!view) continue;
      view.data = data;
      const chart = view.chart;
      chart.data.labels = data.labels;
      const colors = data.chart === 'deviation' ? DEVIATION_COLORS : SERIES_COLORS;
      chart.data.datasets = data.series.map((s, i) => ({
        label: s.label,
        data: s.values.map((v) => (Number.isFinite(v) ? v : 0)),
        backgroundColor: colors[i % colors.length],
        borderColor: HIGHLIGHT_BORDER,
        borderWidth: data.strokeIds.map((id) => (id === this.highlighted ? 3 : 0)),
      }));
      const title = chart.options.plugins?.title;
      if (title) title.text = data.title;
      const y = chart.options.scales?.y;
      if (y && 'title' in y && y.title) y.title.text = data.axis;
      chart.update('none');
    }
    this.renderSpread(spread);
  }

  /** Outlines the bars of one stroke in every chart (the selected curve's), or none. */
  highlight(strokeId: string | null): void {
    if (strokeId === this.highlighted) return;
    this.highlighted = strokeId;
    for (const { data, chart } of this.bars.values()) {
      for (const dataset of chart.data.datasets)
        dataset.borderWidth = data.strokeIds.map((id) => (id === strokeId ? 3 : 0));
      chart.update('none');
    }
  }

  /** Every bar's rectangle in client CSS pixels (zero-height bars included: their column still picks them). */
  barRects(curveOf: (strokeId: string) => string | null): BarRect[] {
    const out: BarRect[] = [];
    for (const { data, chart, canvas } of this.bars.values()) {
      const box = canvas.getBoundingClientRect();
      data.series.forEach((series, datasetIndex) => {
        const meta = chart.getDatasetMeta(datasetIndex);
        meta.data.forEach((element, index) => {
          const strokeId = data.strokeIds[index];
          if (strokeId === undefined) return;
          const p = element.getProps(['x', 'y', 'base', 'width'], true) as unknown as {
            x: number;
            y: number;
            base: number;
            width: number;
          };
          out.push({
            chart: data.chart,
            series: series.name,
            strokeId,
            curveId: curveOf(strokeId),
            x: box.left + p.x - p.width / 2,
            y: box.top + Math.min(p.y, p.base),
            width: p.width,
            height: Math.abs(p.base - p.y),
            highlighted: strokeId === this.highlighted,
          });
        });
      });
    }
    return out;
  }

  dispose(): void {
    for (const { chart } of this.bars.values()) chart.destroy();
    this.bars.clear();
    this.spread?.destroy();
    this.spread = null;
    this.element.remove();
  }

  private addCanvas(testId: string, title: string): HTMLCanvasElement {
    const box = document.createElement('div');
    box.className = 'analysis-chart';
    const canvas = document.createElement('canvas');
    canvas.dataset.testid = testId;
    canvas.title = title;
    canvas.setAttribute('role', 'img');
    canvas.setAttribute('aria-label', title);
    box.append(canvas);
    this.element.append(box);
    return canvas;
  }

  private createBarChart(canvas: HTMLCanvasElement, name: BarChartName): Chart<'bar'> {
    const config: ChartConfiguration<'bar'> = {
      type: 'bar',
      data: { labels: [], datasets: [] },
      options: {
        animation: false,
        responsive: true,
        maintainAspectRatio: false,
        // A click anywhere in a stroke's column picks it: thin or zero-height bars stay easy to hit.
        interaction: { mode: 'index', intersect: false },
        onClick: (event, _elements, chart) => {
          if (!event.native) return;
          const hit = chart.getElementsAtEventForMode(event.native, 'index', { intersect: false }, true)[0];
          const strokeId = hit ? this.bars.get(name)?.data.strokeIds[hit.index] : undefined;
          if (strokeId) this.onPick(strokeId);
        },
        plugins: {
          title: { display: true, text: '', color: TEXT, font: { size: 12, weight: 'bold' } },
          legend: { labels: { color: TEXT, boxWidth: 12, font: { size: 11 } } },
          tooltip: { mode: 'index', intersect: false },
        },
        scales: {
          x: { ticks: { color: TEXT }, grid: { color: GRID } },
          // Bytes on a log axis: a curve's few hundred key bytes stay visible beside its stroke's tens of kB.
          y: {
            type: name === 'dataSize' ? 'logarithmic' : 'linear',
            beginAtZero: name !== 'dataSize',
            ticks: { color: TEXT, font: { size: 10 } },
            grid: { color: GRID },
            title: { display: true, text: '', color: TEXT, font: { size: 10 } },
          },
        },
      },
    };
    return new Chart(canvas, config);
  }

  private renderSpread(spread: SpreadData): void {
    const datasets = [
      {
        label: 'Max deviation (% of D)',
        data: spread.maxDeviationPctD.map((p) => ({ x: p.x, y: p.y })),
        borderColor: DEVIATION_COLORS[1],
        backgroundColor: DEVIATION_COLORS[1],
        yAxisID: 'y',
      },
      {
        label: 'Freehand angle (°)',
        data: spread.freehandAngleDeg.map((p) => ({ x: p.x, y: p.y })),
        borderColor: SERIES_COLORS[0],
        backgroundColor: SERIES_COLORS[0],
        yAxisID: 'angle',
      },
      {
        label: 'Curve angle (°)',
        data: spread.curveAngleDeg.map((p) => ({ x: p.x, y: p.y })),
        borderColor: SERIES_COLORS[1],
        backgroundColor: SERIES_COLORS[1],
        yAxisID: 'angle',
      },
    ];
    if (this.spread) {
      this.spread.data.datasets = datasets;
      this.spread.update('none');
      return;
    }
    this.spread = new Chart(this.spreadCanvas, {
      type: 'line',
      data: { datasets },
      options: {
        animation: false,
        responsive: true,
        maintainAspectRatio: false,
        plugins: {
          title: {
            display: true,
            text: 'Spread over the drawing (sorted per stroke)',
            color: TEXT,
            font: { size: 12, weight: 'bold' },
          },
          legend: { labels: { color: TEXT, boxWidth: 12, font: { size: 11 } } },
        },
        scales: {
          x: {
            type: 'linear',
            min: 0,
            max: 100,
            ticks: { color: TEXT, font: { size: 10 } },
            grid: { color: GRID },
            title: { display: true, text: '% of strokes at or below', color: TEXT, font: { size: 10 } },
          },
          y: {
            beginAtZero: true,
            position: 'left',
            ticks: { color: DEVIATION_COLORS[1], font: { size: 10 } },
            grid: { color: GRID },
            title: { display: true, text: '% of D', color: TEXT, font: { size: 10 } },
          },
          angle: {
            beginAtZero: true,
            position: 'right',
            ticks: { color: SERIES_COLORS[1], font: { size: 10 } },
            grid: { drawOnChartArea: false },
            title: { display: true, text: 'degrees', color: TEXT, font: { size: 10 } },
          },
        },
      },
    });
  }
}

function emptyChart(chart: BarChartName): BarChartData {
  return { chart, title: '', axis: '', labels: [], strokeIds: [], series: [] };
}
