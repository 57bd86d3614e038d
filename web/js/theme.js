// The theme before the page is drawn (a classic script in <head>, so there is no flash of the
// other one): the saved choice, else the system's preference. main.js switches it.
document.documentElement.dataset.theme = localStorage.getItem('wrmr.theme') || (matchMedia('(prefers-color-scheme: light)').matches ? 'light' : 'dark');
