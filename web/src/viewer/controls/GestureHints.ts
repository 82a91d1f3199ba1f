import { GESTURES, type Gesture } from './gestures.js';

export interface GestureHintsOptions {
	/** The gestures to list. Default: `GESTURES`, the one list the controls' aria-label uses too. */
	gestures?: readonly Gesture[];
	/** Where the dismissal is remembered. Default: `window.localStorage` (none when unavailable). */
	storage?: Pick<Storage, 'getItem' | 'setItem'> | null;
	/** The storage key. Default 'selvedge.viewHints.dismissed'. */
	storageKey?: string;
}

const DEFAULT_KEY = 'selvedge.viewHints.dismissed';

/**
 * The view's gestures, shown once over the view until dismissed ("Got it"); the dismissal is kept in
 * localStorage, so a returning visitor sees only a small "?" button that shows them again. The box
 * lets pointer events through to the canvas (only its buttons take them), so it never blocks a drag.
 */
export class GestureHints {

	readonly element: HTMLElement;
	readonly openButton: HTMLButtonElement;

	private readonly storage: Pick<Storage, 'getItem' | 'setItem'> | null;
	private readonly storageKey: string;
	private readonly closeButton: HTMLButtonElement;

	constructor( container: HTMLElement, options: GestureHintsOptions = {} ) {

		// Its own document (a page may build it in another); the global one where there is none (tests).
		const document = container.ownerDocument ?? globalThis.document;
		this.storage = options.storage !== undefined ? options.storage : defaultStorage();
		this.storageKey = options.storageKey ?? DEFAULT_KEY;

		this.element = document.createElement( 'aside' );
		this.element.className = 'view-hints';
		this.element.setAttribute( 'aria-label', 'How to move the view' );
		const list = document.createElement( 'ul' );
		for ( const gesture of options.gestures ?? GESTURES ) {

			const item = document.createElement( 'li' );
			const input = document.createElement( 'strong' );
			input.textContent = gesture.input;
			item.append( input, `: ${ gesture.action }` );
			list.append( item );

		}

		this.closeButton = document.createElement( 'button' );
		this.closeButton.type = 'button';
		this.closeButton.className = 'view-hints-close';
		this.closeButton.textContent = 'Got it';
		this.element.append( list, this.closeButton );

		this.openButton = document.createElement( 'button' );
		this.openButton.type = 'button';
		this.openButton.className = 'view-hints-open';
		this.openButton.textContent = '?';
		this.openButton.title = 'How to move the view';
		this.openButton.setAttribute( 'aria-label', 'How to move the view' );

		this.closeButton.addEventListener( 'click', this.onClose );
		this.openButton.addEventListener( 'click', this.onOpen );
		container.append( this.element, this.openButton );
		this.setShown( ! this.dismissed );

	}

	/** Whether the hints were dismissed, now or on an earlier visit. */
	get dismissed(): boolean {

		try {

			return this.storage?.getItem( this.storageKey ) === '1';

		} catch {

			return false; // storage refused (privacy settings): show the hints

		}

	}

	/** Whether the hints are shown. */
	get shown(): boolean {

		return ! this.element.hidden;

	}

	dispose(): void {

		this.closeButton.removeEventListener( 'click', this.onClose );
		this.openButton.removeEventListener( 'click', this.onOpen );
		this.element.remove();
		this.openButton.remove();

	}

	private setShown( shown: boolean ): void {

		this.element.hidden = ! shown;
		this.openButton.hidden = shown;

	}

	private readonly onClose = (): void => {

		try {

			this.storage?.setItem( this.storageKey, '1' );

		} catch {

			// Not remembered; hidden for this page all the same.

		}

		this.setShown( false );

	};

	private readonly onOpen = (): void => this.setShown( true );

}

function defaultStorage(): Storage | null {

	try {

		return typeof window !== 'undefined' ? window.localStorage : null;

	} catch {

		return null;

	}

}
