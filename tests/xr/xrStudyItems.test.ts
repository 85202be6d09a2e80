import { describe, expect, it } from 'vitest';
import type { DrawingState } from '../../src/ui/DrawingController';
import { XR_STUDY_METHOD_LABELS, xrPanelRows, xrStudyItemStates } from '../../src/xr/xrPanelLayout';

describe('the XR panel’s study items', () => {
  it('has the method beside the task on the Drawing row, stepping like it and locked while a task runs', () => {
    const rows = xrPanelRows({ panel: { layers: [] } } as unknown as DrawingState);
    const drawing = rows.find((r) => r.label === 'Drawing')!;
    const ids = drawing.items.map((i) => i.id);
    expect(ids.slice(ids.indexOf('study-task'), ids.indexOf('study-task') + 4)).toEqual([
      'study-task',
      'study-method',
      'study-start',
      'study-status',
    ]);
    const states = new Map(
      xrStudyItemStates({ task: 'task1', method: 'freehand-follow', running: true, status: '2: 14.3 s repeat' }),
    );
    expect(states.get('study-method')).toEqual({ label: 'Follow', disabled: true });
    expect(states.get('study-task')).toEqual({ label: 'Task 1', disabled: true });
    expect(states.get('study-status')).toEqual({ label: '2: 14.3 s repeat' });
    expect(Object.values(XR_STUDY_METHOD_LABELS).every((l) => l.length <= 9)).toBe(true);
  });
});
