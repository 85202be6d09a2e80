import { cleanName, participantName } from '../../core/collab/presence';

/** The name the user chose for rooms, kept in this browser. */
const STORAGE_KEY = 'draw2vector.collab.name';

type NameStorage = Pick<Storage, 'getItem' | 'setItem' | 'removeItem'>;

function defaultStorage(): NameStorage | null {
  try {
    return typeof localStorage === 'undefined' ? null : localStorage;
  } catch {
    return null; // storage blocked by the browser's settings
  }
}

/** The local participant's name: the stored one, else the default for this client id. */
export function loadParticipantName(clientId: number, storage: NameStorage | null = defaultStorage()): string {
  let stored: string | null = null;
  try {
    stored = storage?.getItem(STORAGE_KEY) ?? null;
  } catch {
    // Unreadable storage: the default name will do.
  }
  return participantName(stored, clientId);
}

/** Keeps the name the user typed (cleaned; an empty one forgets it) and returns the name to show. */
export function saveParticipantName(
  name: string,
  clientId: number,
  storage: NameStorage | null = defaultStorage(),
): string {
  const cleaned = cleanName(name);
  try {
    if (cleaned) storage?.setItem(STORAGE_KEY, cleaned);
    else storage?.removeItem(STORAGE_KEY);
  } catch {
    // A full or blocked storage: the name holds for this visit.
  }
  return participantName(cleaned, clientId);
}
