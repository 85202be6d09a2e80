import { sanitizeDownloadName } from '../core/files/fileNames';

/**
 * Hands a file to the browser's download (an anchor with a blob URL: no dependency, works in Edge on HoloLens 2,
 * whose downloads land in its Downloads folder). The URL is revoked after the click has taken it. The name is
 * sanitized here, so that no caller can hand a model's hostile name ("<img …>../../x") to the file system.
 */
export function downloadBlob(blob: Blob, fileName: string): void {
  const url = URL.createObjectURL(blob);
  const a = document.createElement('a');
  a.href = url;
  a.download = sanitizeDownloadName(fileName);
  a.rel = 'noopener';
  a.style.display = 'none';
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 60_000);
}
