import { describe, expect, it } from 'vitest';
import { classifyReference, refusedResource } from '../../../src/core/files/resourceUri';

describe('classifyReference: the one reading of a companion reference the loader and the CLI share', () => {
  it.each([
    ['data:application/octet-stream;base64,AAAA', { kind: 'data' }],
    ['DATA:image/png;base64,AA', { kind: 'data' }],
    ['http://example.com/a.bin', { kind: 'scheme', scheme: 'http' }],
    ['FILE:///etc/passwd', { kind: 'scheme', scheme: 'file' }],
    ['blob:https://x/1', { kind: 'scheme', scheme: 'blob' }],
    ['/etc/passwd', { kind: 'absolute' }],
    ['\\\\server\\share\\a.bin', { kind: 'absolute' }],
    ['C:\\models\\a.bin', { kind: 'absolute' }],
    ['c:/models/a.bin', { kind: 'absolute' }],
    ['textures/rock.png', { kind: 'relative' }],
    ['../outside.bin', { kind: 'relative' }],
    ['rock%20skin.png', { kind: 'relative' }],
  ])('%s', (uri, expected) => {
    expect(classifyReference(uri)).toEqual(expected);
  });
});

describe('refusedResource', () => {
  const files = { kind: 'files' as const, isCompanion: (uri: string) => uri === 'rock.bin' || uri === '/rock.bin' };

  it('a model from disk reads data: URIs and its opened files only', () => {
    expect(refusedResource('data:,x', files)).toBeNull();
    expect(refusedResource('rock.bin', files)).toBeNull();
    expect(refusedResource('https://evil.example/rock.bin', files)).toMatch(
      /web address \(https:\).*never makes the app fetch/,
    );
    expect(refusedResource('C:\\rock.bin', files)).toMatch(/points outside the opened files/);
    expect(refusedResource('%2E%2E/rock.bin', files)).toMatch(/points outside the opened files/);
    expect(refusedResource('other.bin', files)).toMatch(/is not among the opened files/);
  });

  it('an absolute path that names an opened file by its name is that file (the loader matches by name)', () => {
    expect(refusedResource('/rock.bin', files)).toBeNull();
  });

  it('a model from a URL reads its own origin only', () => {
    const url = { kind: 'url' as const, modelUrl: 'https://scans.example/site/rock.gltf' };
    expect(refusedResource('rock.bin', url)).toBeNull();
    expect(refusedResource('/other/rock.bin', url)).toBeNull();
    expect(refusedResource('https://cdn.example/rock.bin', url)).toMatch(/another server \(https:\/\/cdn.example\)/);
    expect(refusedResource('file:///etc/passwd', url)).toMatch(/file: address/);
  });
});
