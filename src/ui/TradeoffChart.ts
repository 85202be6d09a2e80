/**
 * The live-tuning trade-off chart: data-size reduction (%) against deviation (% of D, mean and max) over a
 * range of tolerances, with the current setting marked. Chart.js 4, loaded on first use (a chunk of its own:
 * the app starts without it), with only the pieces a scatter-with-lines chart needs registered, and no
 * animation (it redraws on every tuning change).
 */
import type { Chart, ChartDataset } from 'chart.js';

/** One tolerance of the curve, as the worker computes it. */
export interface TradeoffChartPoint {
  /** Fraction of D. */
  tolerance: number;
  reductionPct: number;
  meanPctD: number;
  maxPctD: number;
}

/** The current setting: the preview's (or the curves') reduction and deviation. */
export interface TradeoffMarker {
  reductionPct: number;
  meanPctD: number;
  maxPctD: number;
}

const MEAN_COLOUR = '#4aa3ff';
const MAX_COLOUR = '#ff8a4a';
const MARK_COLOUR = '#ffffff';

type XY = { x: number; y: number; tolerance?: number };

let loading: Promise<typeof import('chart.js')> | null = null;

/** Chart.js with the scatter chart's controller, elements, scale and plugins registered (once). */
function loadChartJs(): Promise<typeof import('chart.js')> {
  loading ??= import('chart.js').then((lib) => {
    lib.Chart.register(
      lib.ScatterController,
      lib.LineElement,
      lib.PointElement,
      lib.LinearScale,
      lib.Legend,
      lib.Tooltip,
    );
    return lib;
  });
  return loading;
}

export class TradeoffChart {
  private chart: Chart<'scatter', XY[]> | null = null;
  private creating: Promise<void> | null = null;
  private latest: { points: TradeoffChartPoint[]; marker: TradeoffMarker | null } | null = null;

  constructor(private readonly canvas: HTMLCanvasElement) {}

  /** Draws `points` (and the marker); the first call loads Chart.js, later ones only update the data. */
  async show(points: TradeoffChartPoint[], marker: TradeoffMarker | null): Promise<void> {
    this.latest = { points, marker };
    if (!this.chart) {
      this.creating ??= this.create();
      await this.creating;
    }
    const chart = this.chart;
    if (!chart || this.latest === null) return;
    const { points: shown, marker: mark } = this.latest;
    const [mean, max, markMean, markMax] = chart.data.datasets;
    mean.data = shown.map((p) => ({ x: p.meanPctD, y: p.reductionPct, tolerance: p.tolerance }));
    max.data = shown.map((p) => ({ x: p.maxPctD, y: p.reductionPct, tolerance: p.tolerance }));
    markMean.data = mark ? [{ x: mark.meanPctD, y: mark.reductionPct }] : [];
    markMax.data = mark ? [{ x: mark.maxPctD, y: mark.reductionPct }] : [];
    chart.update('none');
  }

  /** Removes the chart (its canvas stays in the panel). */
  clear(): void {
    this.latest = null;
    if (!this.chart) return;
    for (const dataset of this.chart.data.datasets) dataset.data = [];
    this.chart.update('none');
  }

  dispose(): void {
    this.chart?.destroy();
    this.chart = null;
  }

  private async create(): Promise<void> {
    const { Chart } = await loadChartJs();
    const line = (label: string, colour: string): ChartDataset<'scatter', XY[]> => ({
      label,
      data: [],
      showLine: true,
      borderColor: colour,
      backgroundColor: colour,
      pointRadius: 2.5,
      borderWidth: 1.5,
    });
    const mark = (label: string, colour: string): ChartDataset<'scatter', XY[]> => ({
      label,
      data: [],
      borderColor: MARK_COLOUR,
      backgroundColor: colour,
      pointRadius: 6,
      pointStyle: 'rectRot',
      borderWidth: 2,
    });
    const axis = (text: string) => ({
      title: { display: true, text, color: '#9aa4b2', font: { size: 11 } },
      ticks: { color: '#9aa4b2', font: { size: 10 }, maxTicksLimit: 5 },
      grid: { color: '#2b323c' },
    });
    this.chart = new Chart<'scatter', XY[]>(this.canvas, {
      type: 'scatter',
      data: {
        datasets: [
          line('mean', MEAN_COLOUR),
          line('max', MAX_COLOUR),
          mark('now (mean)', MEAN_COLOUR),
          mark('now (max)', MAX_COLOUR),
        ],
      },
      options: {
        animation: false,
        responsive: true,
        maintainAspectRatio: false,
        scales: {
          x: { type: 'linear', min: 0, ...axis('deviation, % of D') },
          y: { type: 'linear', max: 100, ...axis('size reduction, %') },
        },
        plugins: {
          legend: { labels: { color: '#c9d1d9', boxWidth: 10, font: { size: 10 } } },
          tooltip: {
            callbacks: {
              label: (item) => {
                const p = item.raw as XY;
                const at =
                  p.tolerance === undefined ? 'current setting' : `tolerance ${(p.tolerance * 100).toPrecision(2)} %`;
                return `${item.dataset.label}: ${p.x.toFixed(3)} % of D, −${p.y.toFixed(1)} % size (${at})`;
              },
            },
          },
        },
      },
    });
  }
}
