// The kinds of crack event the page marks (events.json: a nucleation starts a crack, a merger
// joins two, a separation cuts a piece off; growths are the crack lines and are not marked),
// with their colours, shared by the 3D markers and the event strip.

export const EVENT_STYLE = {
  nucleation: { color: '#f59e0b', label: 'nucleation' },
  merger: { color: '#c026d3', label: 'merger' },
  separation: { color: '#059669', label: 'separation' },
};

/** The events of `events` that the page marks, in their order. */
export function markedEvents(events) {
  return events.filter((e) => e && EVENT_STYLE[e.kind] && Number.isFinite(e.time) && Number.isInteger(e.bond));
}
