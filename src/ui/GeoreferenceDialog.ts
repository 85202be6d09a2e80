/**
 * The user's georeference: where the model's file origin sits in a projected CRS (easting, northing, height and
 * an EPSG code), and which file axis is up. A file's own georeference (glTF `asset.extras.georeference`,
 * `CESIUM_RTC`) is shown and may be overridden. World coordinates (CSV `world_*`, DXF, GeoJSON) follow it.
 */
import { resolveCrs } from '../core/georef/crs';
import type { Georeference, ModelFrame, SignedAxis, UpAxis } from '../core/georef/modelFrame';

export interface UserGeoreference {
  origin: [number, number, number];
  epsg: number | null;
  up: UpAxis;
  /** The file axis pointing north, for structural orientation; absent: the convention for the up axis. */
  north?: SignedAxis;
}

export class GeoreferenceDialog {
  private readonly dialog: HTMLDialogElement;
  private readonly field: (id: string) => HTMLInputElement;
  private readonly error: HTMLElement;
  /** The frame shown when opened. */
  current: () => ModelFrame | null = () => null;
  /** Apply (a georeference) or clear (null). */
  onApply: (georeference: UserGeoreference | null) => void = () => {};

  constructor(host: HTMLElement) {
    this.dialog = document.createElement('dialog');
    this.dialog.className = 'georeference-dialog';
    this.dialog.dataset.testid = 'georeference-dialog';
    this.dialog.innerHTML = `
      <form method="dialog">
        <h2>Georeference</h2>
        <p class="hint">World coordinates of the model file's origin, in a projected CRS (metres). Exports in world
          coordinates (CSV world_x/y/z, DXF, GeoJSON) add them to the file's coordinates, turned Z-up.</p>
        <p class="hint" data-testid="geo-source"></p>
        <label class="field">Easting <input data-testid="geo-east" inputmode="decimal" /></label>
        <label class="field">Northing <input data-testid="geo-north" inputmode="decimal" /></label>
        <label class="field">Height <input data-testid="geo-height" inputmode="decimal" value="0" /></label>
        <label class="field">EPSG <input data-testid="geo-epsg" inputmode="numeric" placeholder="e.g. 32633 (UTM 33N)" /></label>
        <label class="field">Up axis of the file
          <select data-testid="geo-up"><option value="y">Y (glTF)</option><option value="z">Z (most OBJ/PLY scans)</option></select>
        </label>
        <label class="field" title="For dip directions: which file axis points north (a scan in a local scanner frame)">North axis of the file
          <select data-testid="geo-north-axis">
            <option value="">convention (−Z for Y up, +Y for Z up)</option>
            <option value="+x">+X</option><option value="-x">−X</option>
            <option value="+y">+Y</option><option value="-y">−Y</option>
            <option value="+z">+Z</option><option value="-z">−Z</option>
          </select>
        </label>
        <p class="error" data-testid="geo-error" role="alert"></p>
        <div class="buttons">
          <button type="button" data-testid="geo-apply">Apply</button>
          <button type="button" data-testid="geo-clear">Remove</button>
          <button type="button" data-testid="geo-cancel">Cancel</button>
        </div>
      </form>`;
    host.append(this.dialog);
    this.field = (id) => this.dialog.querySelector(`[data-testid="${id}"]`) as HTMLInputElement;
    this.error = this.dialog.querySelector('[data-testid="geo-error"]') as HTMLElement;
    this.field('geo-apply').addEventListener('click', () => this.apply());
    this.field('geo-clear').addEventListener('click', () => {
      this.onApply(null);
      this.dialog.close();
    });
    this.field('geo-cancel').addEventListener('click', () => this.dialog.close());
  }

  open(): void {
    const frame = this.current();
    if (!frame) return;
    const g = frame.georeference;
    this.field('geo-east').value = g ? String(g.origin[0]) : '';
    this.field('geo-north').value = g ? String(g.origin[1]) : '';
    this.field('geo-height').value = g ? String(g.origin[2]) : '0';
    this.field('geo-epsg').value = g?.epsg ? String(g.epsg) : '';
    (this.dialog.querySelector('[data-testid="geo-up"]') as HTMLSelectElement).value = frame.up;
    (this.dialog.querySelector('[data-testid="geo-north-axis"]') as HTMLSelectElement).value = frame.north ?? '';
    (this.dialog.querySelector('[data-testid="geo-source"]') as HTMLElement).textContent = describeSource(g);
    this.error.textContent = '';
    this.dialog.showModal();
  }

  private apply(): void {
    const number = (id: string, what: string): number => {
      const text = this.field(id).value.trim().replace(',', '.');
      const value = Number(text);
      if (text === '' || !Number.isFinite(value)) throw new Error(`${what} must be a number (got "${text}")`);
      return value;
    };
    try {
      const origin: [number, number, number] = [
        number('geo-east', 'Easting'),
        number('geo-north', 'Northing'),
        number('geo-height', 'Height'),
      ];
      const epsgText = this.field('geo-epsg').value.trim();
      let epsg: number | null = null;
      if (epsgText !== '') {
        epsg = Number(epsgText.replace(/^EPSG:/i, ''));
        if (!Number.isInteger(epsg) || epsg <= 0) throw new Error(`EPSG must be a whole number (got "${epsgText}")`);
        // Refuse codes the exports could not convert to WGS84 now rather than at export time.
        const crs = resolveCrs(epsg);
        if (crs.kind === 'geographic')
          throw new Error(`EPSG:${epsg} is geographic (degrees): give a projected CRS in metres`);
      }
      const up = (this.dialog.querySelector('[data-testid="geo-up"]') as HTMLSelectElement).value as UpAxis;
      const north = (this.dialog.querySelector('[data-testid="geo-north-axis"]') as HTMLSelectElement).value;
      if (north !== '' && north[1] === up)
        throw new Error(`North cannot be the up axis (${up.toUpperCase()}): pick a horizontal axis`);
      this.onApply({ origin, epsg, up, ...(north !== '' && { north: north as SignedAxis }) });
      this.dialog.close();
    } catch (error) {
      this.error.textContent = (error as Error).message;
    }
  }
}

function describeSource(g: Georeference | null): string {
  if (!g) return 'The model has no georeference.';
  if (g.source === 'gltf-extras') return 'From the file (asset.extras.georeference).';
  if (g.source === 'cesium-rtc') return 'From the file (CESIUM_RTC centre, Earth-centred).';
  return 'Entered by you.';
}
