// The page's entry. An embed (`?embed=1`) waits its turn first (lazy.js): until its frame
// nears the viewport it shows its light first frame and loads nothing more, not even the
// playground's modules (app.js), whose loading and evaluation would cost its page's thread;
// the full page starts at once.
import { readUrl } from './url.js';
import { showWaiting, hideCover, whenNear } from './lazy.js';
import { presetSentence } from './explain.js';

/** The cover's name of the scenario a link asks for (before the core is loaded). */
function scenarioName(view) {
  const raw = new URL(location.href).searchParams.get('preset') ?? 'paper';
  const title = presetSentence(raw)?.split(' — ')[0] ?? 'a scenario of the link';
  return view.scenario ? `${title}, changed by the link` : title;
}

const view = readUrl(location.href);
if (view.embed) {
  showWaiting(scenarioName(view));
  await whenNear(document.documentElement);
  hideCover();
  document.body.dataset.state = 'running';
}
const app = await import('./app.js');
await app.start(view);
