export interface ViewControlsEventMap {
	/** The pose changed (or, from the keyboard, the target or spin). */
	change: {};
	/** A drag or touch gesture started. */
	start: {};
	/** It ended (every pointer lifted). */
	end: {};
}

// One object per event type, dispatched again and again: input handlers allocate nothing for them.
export const CHANGE_EVENT = { type: 'change' } as const;
export const START_EVENT = { type: 'start' } as const;
export const END_EVENT = { type: 'end' } as const;
