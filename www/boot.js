// Runs before the page is laid out (a classic script in <head>, the only one): an embed
// (`?embed=1`) is laid out at first as its light first frame only, so that a frame waiting
// its turn (lazy.js) costs its page almost no style and layout work. lazy.js lifts the class
// when the embed runs.
if (/[?&]embed=(1|true)(&|$)/.test(location.search)) document.documentElement.classList.add('embed-boot');
