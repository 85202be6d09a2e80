import { type Camera, Matrix4, type Object3D, Quaternion, type Ray, Vector3 } from 'three';
import type { Awareness } from 'y-protocols/awareness';
import {
  type ParticipantRole,
  type ParticipantRow,
  participantColour,
  participantRows,
  placementToSeeFrom,
  type Quat,
  type Vec3,
} from '../../core/collab/presence';
import type { Rgb } from '../../core/document/records';
import type { SampleBuffer } from '../../core/document/samples';
import { PresenceView } from '../../scene/PresenceView';
import { type FollowControls, PresenceFollow } from './follow';
import { PresencePublisher, type PresencePublisherOptions } from './PresencePublisher';
import { loadParticipantName, saveParticipantName } from './participantName';
import { type PresenceQaParticipant, RemotePresence } from './RemotePresence';

/** What presence needs of the app: narrow, so that it runs on plain three.js objects (and in Node). */
export interface PresenceDeps {
  /** Where the other participants' objects go (the viewer's scene). */
  scene: Object3D;
  /** The viewer's camera: the local head, and what Follow moves. */
  camera: Camera;
  /** The orbit controls: Follow sets their target; the user's first orbit, pan or zoom stops it. */
  controls: FollowControls;
  requestRender(): void;
  /** The open model's root (model space → world), or null. */
  modelRoot(): Object3D | null;
  /** The local cursor on the surface (model space), or null. */
  cursor(): { readonly pointModel: Vector3; readonly normalModel: Vector3 } | null;
  /** In XR: the pointing source's ray in world space and how far it is drawn; null elsewhere. */
  xrPointer(): { readonly ray: Ray; readonly length: number } | null;
  /** The samples of the freehand stroke being drawn, or null. */
  liveStroke(): SampleBuffer | null;
  brush(): { readonly color: Rgb; readonly radius: number };
  inXr(): boolean;
  /** The frames' clock and the publisher's trailing tick (PresencePublisherOptions); performance.now and setTimeout. */
  clock?: PresencePublisherOptions['clock'];
  schedule?: PresencePublisherOptions['schedule'];
}

const _inner = new Matrix4();
const _innerQ = new Quaternion();
const _headQ = new Quaternion();
const _head = new Vector3();
const _localQ = new Quaternion();
const _local = new Vector3();
const _s = new Vector3();
const _up = new Vector3(0, 1, 0);

interface Joined {
  readonly awareness: Awareness;
  readonly role: ParticipantRole;
  readonly publisher: PresencePublisher;
  readonly remote: RemotePresence;
  readonly follow: PresenceFollow;
  readonly unsubscribe: () => void;
}

/**
 * Presence in a room, from joining to leaving: publishes the local participant, shows the others
 * ({@link PresenceView}), lists them ({@link onRows}, for the ParticipantsPanel and the XR panel) and follows one.
 * Outside a room it shows nothing and sends nothing.
 */
export class PresenceController {
  readonly view: PresenceView;
  /**
   * The participant list changed (a join, a leave, a name, a role, XR, Follow). Not called for cursor, head or stroke
   * updates, which arrive up to 15 times a second per participant: the panel and the XR panel redraw only on change.
   */
  onRows: (rows: ParticipantRow[]) => void = () => {};
  /** What the last emitted rows said, to emit only changes. */
  private rowsKey = '';
  private joined: Joined | null = null;
  private name = '';
  /** Whether the local row last said "in XR". */
  private listedInXr = false;
  private diagonal = 1;

  constructor(private readonly deps: PresenceDeps) {
    this.view = new PresenceView(() => deps.requestRender());
    deps.scene.add(this.view.object);
  }

  get inRoom(): boolean {
    return this.joined !== null;
  }

  /** The participant followed, or null. */
  get following(): number | null {
    return this.joined?.follow.following ?? null;
  }

  /** Starts presence in a room: `role` is what the server granted this participant. */
  join(awareness: Awareness, role: ParticipantRole): void {
    this.leave();
    const d = this.deps;
    this.name = loadParticipantName(awareness.clientID);
    const publisher = new PresencePublisher(
      awareness,
      {
        modelRoot: d.modelRoot,
        cursor: d.cursor,
        ray: d.xrPointer,
        head: () => d.camera,
        liveStroke: d.liveStroke,
        brush: d.brush,
        inXr: d.inXr,
      },
      { name: this.name, role, clock: d.clock, schedule: d.schedule },
    );
    publisher.positionEpsilon = this.positionEpsilon();
    const remote = new RemotePresence(awareness);
    const follow = new PresenceFollow(d.camera, d.controls, () => remote.participants, d.modelRoot, d.requestRender);
    follow.onChange = () => this.emitRows();
    const unsubscribe = remote.subscribe((participants, changed) => {
      this.view.update(participants, changed);
      this.emitRows();
    });
    this.joined = { awareness, role, publisher, remote, follow, unsubscribe };
    this.view.update(remote.participants, remote.participants.keys());
    publisher.tick();
    this.emitRows();
  }

  /** Ends presence: the others see this participant go; their objects leave the scene. */
  leave(): void {
    const j = this.joined;
    if (!j) return;
    this.joined = null;
    j.unsubscribe();
    j.follow.dispose();
    const gone = [...j.remote.participants.keys()];
    j.remote.dispose();
    j.publisher.dispose();
    this.view.update(new Map(), gone);
    this.rowsKey = '';
    this.onRows([]);
  }

  /** The open model (after each model change): presence is drawn on it, and its size sets what counts as a move. */
  setModel(root: Object3D | null, centre: readonly [number, number, number], diagonal: number): void {
    this.diagonal = diagonal > 0 && Number.isFinite(diagonal) ? diagonal : 1;
    this.view.setModel(root, centre, this.diagonal);
    if (this.joined) this.joined.publisher.positionEpsilon = this.positionEpsilon();
  }

  /** Before each render, desktop and XR: the view follows the model, Follow steps, the local state is published. */
  frame(nowMs: number): void {
    this.view.frame();
    const j = this.joined;
    if (!j) return;
    const inXr = this.deps.inXr();
    if (inXr !== this.listedInXr) this.emitRows();
    // A headset is its own camera: Follow is a desktop view.
    if (inXr) j.follow.stop();
    else j.follow.frame(nowMs);
    j.publisher.tick(nowMs);
  }

  /** Follows a participant's view (null stops). */
  follow(clientId: number | null): void {
    const j = this.joined;
    if (!j) return;
    if (clientId === null) j.follow.stop();
    else if (j.remote.participants.has(clientId) && !this.deps.inXr()) j.follow.start(clientId);
  }

  /**
   * Follow in XR, where the headset is the camera: the placement (position, a turn about +Y, the scale kept) that shows
   * the model from where the participant's head is. Null when they publish no head or no model is open. `placement`:
   * the viewer's; apply the result as the XR controller applies a placement (handles, the placement kept for re-entry).
   */
  seeFromPlacement(
    clientId: number,
    placement: Object3D,
  ): { position: Vector3; quaternion: Quaternion; scale: number } | null {
    const head = this.joined?.remote.participants.get(clientId)?.head;
    const root = this.deps.modelRoot();
    if (!head || !root) return null;
    placement.updateWorldMatrix(true, true);
    // The model in the placement's own frame (the display pivot re-centres it there).
    _inner.copy(placement.matrixWorld).invert().multiply(root.matrixWorld);
    _inner.decompose(_head, _innerQ, _s);
    _head.fromArray(head.position).applyMatrix4(_inner);
    _headQ.fromArray(head.orientation).premultiply(_innerQ);
    const camera = this.deps.camera;
    camera.updateWorldMatrix(true, false);
    camera.matrixWorld.decompose(_local, _localQ, _s);
    const scale = placement.scale.x;
    const seen = placementToSeeFrom(
      { position: _head.toArray() as Vec3, orientation: _headQ.toArray() as Quat },
      scale,
      { position: _local.toArray() as Vec3, orientation: _localQ.toArray() as Quat },
    );
    return {
      position: new Vector3().fromArray(seen.position),
      quaternion: new Quaternion().setFromAxisAngle(_up, seen.yaw),
      scale,
    };
  }

  /** The name the user typed: kept in this browser and sent to the room. */
  rename(name: string): void {
    const j = this.joined;
    this.name = saveParticipantName(name, j?.awareness.clientID ?? 0);
    if (!j) return;
    j.publisher.setName(this.name);
    j.publisher.tick();
    this.emitRows();
  }

  qaState(): { inRoom: boolean; following: number | null; shown: number; participants: PresenceQaParticipant[] } {
    return {
      inRoom: this.inRoom,
      following: this.following,
      shown: this.view.count,
      participants: this.joined?.remote.qaState() ?? [],
    };
  }

  dispose(): void {
    this.leave();
    this.view.dispose();
  }

  /** Moves under a ten-thousandth of the model's diagonal are not worth a message. */
  private positionEpsilon(): number {
    return this.diagonal * 1e-4;
  }

  private emitRows(): void {
    const j = this.joined;
    if (!j) return;
    const clientId = j.awareness.clientID;
    this.listedInXr = this.deps.inXr();
    const user = { name: this.name, colour: participantColour(clientId), role: j.role, inXr: this.listedInXr };
    const rows = participantRows({ clientId, user }, j.remote.participants, j.follow.following);
    const key = rowsKey(rows);
    if (key === this.rowsKey) return;
    this.rowsKey = key;
    this.onRows(rows);
  }
}

/** Every field a row shows, in order: equal keys draw equal lists. */
function rowsKey(rows: readonly ParticipantRow[]): string {
  let key = '';
  for (const r of rows)
    key += `${r.clientId}\u0000${r.name}\u0000${r.colour}\u0000${r.role}\u0000${r.inXr}\u0000${r.isLocal}\u0000${r.following}\u0001`;
  return key;
}
