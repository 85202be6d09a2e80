/** Simulated hand-drawn strokes over a surface, with known ground truth: the vectorizer's benchmark. */
export * from './generateCorpus';
export * from './handModel';
export * from './truthCurves';
