// Errors the page met and carried on after (a message it could not read, a failed request):
// logged to the console and kept for the browser test and for debugging.

const errors = [];

export function reportError(e) {
  console.error(e);
  errors.push(String(e));
}

/** The errors so far, oldest first. */
export function pageErrors() { return errors; }
