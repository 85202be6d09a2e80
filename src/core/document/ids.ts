/**
 * Record ids. Branded, so that a layer id cannot be passed where a stroke id is expected; the text is
 * `<kind>:<unique part>` (for example `stroke:k2f9q1xa-00000007`), which lets a parser check the kind.
 */
export type LayerId = string & { readonly __brand: 'LayerId' };
export type StrokeId = string & { readonly __brand: 'StrokeId' };
export type CurveId = string & { readonly __brand: 'CurveId' };
/** Any record id. */
export type DocId = LayerId | StrokeId | CurveId;

interface IdKinds {
  layer: LayerId;
  stroke: StrokeId;
  curve: CurveId;
}
/** The record kinds that have ids; equal to the records' `typeName`s. */
export type IdKind = keyof IdKinds;
export type IdOf<K extends IdKind> = IdKinds[K];

/** Makes new ids. The document skips any id it already holds, so a factory never has to know the document. */
export interface IdFactory {
  next<K extends IdKind>(kind: K): IdOf<K>;
}

/**
 * A counter-based id factory: ids are `<kind>:<prefix><counter, 8 digits>`, so ids of one session sort in
 * creation order. Pass a fixed prefix (tests) for deterministic ids; the default prefix is random, so that
 * sessions (and documents loaded into them) do not reuse each other's ids.
 */
export function createIdFactory(prefix: string = randomPrefix()): IdFactory {
  let counter = 0;
  return {
    next<K extends IdKind>(kind: K): IdOf<K> {
      counter++;
      return `${kind}:${prefix}${String(counter).padStart(8, '0')}` as IdOf<K>;
    },
  };
}

/** True when `value` is a string id of the given kind (`<kind>:` followed by at least one non-space). */
export function isIdOfKind<K extends IdKind>(value: unknown, kind: K): value is IdOf<K> {
  return (
    typeof value === 'string' && value.length > kind.length + 1 && value.startsWith(`${kind}:`) && !/\s/.test(value)
  );
}

function randomPrefix(): string {
  let text = '';
  for (let i = 0; i < 8; i++) text += Math.floor(Math.random() * 36).toString(36);
  return `${text}-`;
}
