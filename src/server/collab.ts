/**
 * The entry of `npm run collab` (see main.ts). Yjs's development mode (NODE_ENV=development, which some shells and
 * process managers set) deep-freezes every value a room stores, and freezing throws on the binary sample arrays of
 * the drawing's records: every stroke would be refused. Yjs reads the variable when it loads, so it is set before
 * anything imports Yjs.
 */
if (process.env.NODE_ENV === 'development') process.env.NODE_ENV = 'production';
await import('./main');

export {};
