import { describe, expect, it } from 'vitest';
import { fetchFailureReason, quoteUrl, refusedModelUrl } from '../../../src/core/files/modelUrl';

const PAGE = 'https://app.example/draw2vector/?model=x';

describe('refusedModelUrl', () => {
  it('lets http(s) addresses through, relative ones resolved against the page', () => {
    for (const url of [
      'https://scans.example/a.glb',
      'http://lan-host:8080/b.glb',
      'models/c.glb',
      '/d.glb',
      ' e.glb ',
    ])
      expect(refusedModelUrl(url, PAGE), url).toBeNull();
  });

  it('refuses every other scheme, naming it', () => {
    for (const [url, scheme] of [
      ['javascript:alert(1)', 'javascript:'],
      ['JavaScript:alert(1)', 'javascript:'],
      ['data:model/gltf-binary;base64,Z2xURg==', 'data:'],
      ['file:///etc/passwd', 'file:'],
      ['blob:https://app.example/1234', 'blob:'],
      ['ftp://host/x.glb', 'ftp:'],
      ['  javascript:void(0)', 'javascript:'],
    ])
      expect(refusedModelUrl(url, PAGE), url).toMatch(
        new RegExp(`only downloads models from http: and https: addresses \\(this one is ${scheme}\\)`),
      );
  });

  it('refuses what is not an address', () => {
    expect(refusedModelUrl('http://[::1', PAGE)).toBe('not a valid address');
  });
});

describe('quoteUrl', () => {
  it('shortens long addresses and hides control characters', () => {
    expect(quoteUrl('javascript:a\nb\u0000')).toBe('javascript:a\ufffdb\ufffd');
    const long = quoteUrl(`data:,${'x'.repeat(10_000)}`);
    expect(long.length).toBe(201);
    expect(long.endsWith('…')).toBe(true);
  });
});

describe('fetchFailureReason', () => {
  it('names CORS for another server, and the https: rule for plain http: there', () => {
    expect(fetchFailureReason('https://other.example/a.glb', PAGE, 'Failed to fetch')).toBe(
      'could not be downloaded: the server is unreachable or does not allow cross-origin requests (CORS) (Failed to fetch)',
    );
    expect(fetchFailureReason('http://other.example/a.glb', PAGE, 'Failed to fetch')).toMatch(
      /\(CORS\) \(Failed to fetch\)\. From another server the app downloads over https: only .*Content-Security-Policy.*: use the https: address$/,
    );
  });

  it('does not blame the policy for the app’s own server', () => {
    const page = 'http://127.0.0.1:4173/';
    expect(fetchFailureReason('/models/a.glb', page, 'x')).not.toMatch(/https: only/);
    expect(fetchFailureReason('http://127.0.0.1:4173/a.glb', page, 'x')).not.toMatch(/https: only/);
  });
});
