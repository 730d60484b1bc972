//! Background stepping, after PhysX's `simulate`/`fetchResults`: a
//! [`Background`] advances its domain on a worker thread of its own while
//! any thread reads the last published state.
//!
//! Three domains take turns: the *truth*, the one that steps, and two views
//! of it ([`Domain::view`]: the particles' positions, velocities, densities,
//! sets and grid, what samples, forces and statistics read). Idle, readers
//! read the truth itself. [`Background::simulate`] puts a view equal to the
//! truth in front of the readers and hands the truth, with the other view,
//! to the worker, which steps the truth and then publishes it into that
//! view. [`Background::fetch_results`] puts the truth back in front, and the
//! view the worker published becomes the one the next `simulate` shows: a
//! frame's `simulate` copies nothing on the caller's thread. The copy is the
//! worker's, after its substeps; the caller makes one only when the truth
//! changed while idle in a way readers see (a load, a synchronous step, a
//! new global wind, a long move of the centre).
//!
//! The worker's substeps run on the domain's own thread pool (`threads`
//! threads); the worker's thread only hands them over and waits. It is
//! started by the first `simulate`, which also lowers the pool threads'
//! priority by [`WORKER_NICE`] (Linux), and joined when the [`Background`]
//! is dropped, after any work in flight has finished.

use crate::domain::{check_center, check_dt, check_wind, no_terrain, Domain};
use crate::error::{panic_message, Error, ErrorKind, Result};
use glam::{DVec2, Vec3};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TryRecvError};
use std::sync::{Mutex, MutexGuard, RwLock, RwLockReadGuard, RwLockWriteGuard};
use std::thread::JoinHandle;

/// How many steps of niceness the domain's pool threads give up once the
/// domain steps in the background ([`Domain::lower_pool_priority`]): the
/// simulator's thread, which wants a core for a fraction of each frame,
/// then gets it at once instead of after a time slice of the worker's.
pub const WORKER_NICE: i32 = 10;

/// A domain stepped in the background; see the module's documentation.
///
/// Every method takes `&self` and may be called from any thread. Readers
/// ([`Background::read`]) never see a state half-made.
pub struct Background {
    /// What readers read: the truth while idle, a view while work is in
    /// flight.
    front: RwLock<Box<Domain>>,
    control: Mutex<Control>,
}

struct Control {
    /// A view that reads as the truth does (published by the last work and
    /// nothing seen by readers changed since), for the next `simulate`.
    fresh: Option<Box<Domain>>,
    /// Views to publish into. With `fresh`, the one in front and the one in
    /// the job there are two in all, once made.
    // Boxed: a view moves between here, the front and the worker as a
    // pointer, never as the domain's bytes.
    #[allow(clippy::vec_box)]
    spare: Vec<Box<Domain>>,
    in_flight: bool,
    /// What `set_global_wind` and `set_center` recorded while work was in
    /// flight, for the next `simulate`.
    wind: Option<Vec3>,
    center: Option<DVec2>,
    worker: Option<Worker>,
}

/// What the worker is given: the truth to step and a view to publish into
/// (none the first time: the worker makes it).
struct Job {
    truth: Box<Domain>,
    view: Option<Box<Domain>>,
    dt_s: f64,
    wind: Option<Vec3>,
    center: Option<DVec2>,
}

/// What the worker gives back: `view` reads as `truth` unless `published`
/// is false (a panic while copying: then the view is lost).
struct Done {
    truth: Box<Domain>,
    view: Option<Box<Domain>>,
    published: bool,
    result: Result<()>,
}

struct Worker {
    jobs: Option<SyncSender<Job>>,
    done: Receiver<Done>,
    thread: Option<JoinHandle<()>>,
}

impl Drop for Worker {
    fn drop(&mut self) {
        // Closing the queue ends the worker's loop.
        drop(self.jobs.take());
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn internal(what: &str, panic: &(dyn std::any::Any + Send)) -> Error {
    Error::new(
        ErrorKind::Internal,
        format!(
            "internal error (a bug in windsph): {what} panicked: {}",
            panic_message(panic)
        ),
    )
}

/// The worker's loop: step, publish, hand back, until the queue closes.
fn work(jobs: Receiver<Job>, done: SyncSender<Done>) {
    for mut job in jobs {
        let result = catch_unwind(AssertUnwindSafe(|| {
            if let Some(w) = job.wind {
                job.truth.set_global_wind(w)?;
            }
            if let Some(c) = job.center {
                job.truth.set_center(c.x, c.y)?;
            }
            job.truth.step(job.dt_s)
        }))
        .unwrap_or_else(|p| Err(internal("the background step", &*p)));
        // An error leaves a valid state (Budget: partly advanced; Unstable:
        // laid anew), so it is published as well.
        let truth = &job.truth;
        let view = catch_unwind(AssertUnwindSafe(|| match job.view {
            Some(mut v) => {
                truth.publish_into(&mut v);
                v
            }
            None => Box::new(truth.view()),
        }));
        let (view, published) = match view {
            Ok(v) => (Some(v), true),
            Err(_) => (None, false),
        };
        let back = Done {
            truth: job.truth,
            view,
            published,
            result,
        };
        if done.send(back).is_err() {
            return;
        }
    }
}

impl Background {
    /// Takes `domain` into background stepping; idle until
    /// [`Background::simulate`].
    pub fn new(domain: Domain) -> Background {
        Background {
            front: RwLock::new(Box::new(domain)),
            control: Mutex::new(Control {
                fresh: None,
                spare: Vec::with_capacity(2),
                in_flight: false,
                wind: None,
                center: None,
                worker: None,
            }),
        }
    }

    /// The state readers see: the domain itself while idle, the last
    /// published state while work is in flight. Holding the guard delays
    /// the next `fetch_results` and every change.
    pub fn read(&self) -> RwLockReadGuard<'_, Box<Domain>> {
        // A panic caught while the lock was held left the domain as a
        // synchronous call would have: readable.
        self.front.read().unwrap_or_else(|e| e.into_inner())
    }

    fn write(&self) -> RwLockWriteGuard<'_, Box<Domain>> {
        self.front.write().unwrap_or_else(|e| e.into_inner())
    }

    fn control(&self) -> MutexGuard<'_, Control> {
        self.control.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Whether work started by `simulate` has not yet been fetched.
    pub fn in_flight(&self) -> bool {
        self.control().in_flight
    }

    /// Starts advancing the fluid by `dt_s` on the worker and returns at
    /// once. The substeps, the carried remainder and `max_substeps` are
    /// [`Domain::step`]'s; a wind or centre recorded while the last work was
    /// in flight takes effect first (the wind, then the centre).
    ///
    /// Errors: `Busy` while earlier work has not been fetched; `dt_s` as
    /// [`Domain::step`] checks it; `NoTerrain`. Errors of the work itself
    /// come from [`Background::fetch_results`].
    pub fn simulate(&self, dt_s: f64) -> Result<()> {
        let mut c = self.control();
        if c.in_flight {
            return Err(Error::new(
                ErrorKind::Busy,
                "simulate: the work of the last simulate is in flight; call fetch_results first",
            ));
        }
        check_dt(dt_s)?;
        self.read().terrain().ok_or_else(no_terrain)?;
        if c.worker.is_none() {
            c.worker = Some(start_worker()?);
            self.read().lower_pool_priority(WORKER_NICE);
        }
        let shown = match c.fresh.take() {
            Some(v) => v,
            None => {
                let truth = self.read();
                match c.spare.pop() {
                    Some(mut v) => {
                        truth.publish_into(&mut v);
                        v
                    }
                    None => Box::new(truth.view()),
                }
            }
        };
        // The second view, the first time, is the worker's to make.
        let view = c.spare.pop();
        let truth = std::mem::replace(&mut *self.write(), shown);
        let job = Job {
            truth,
            view,
            dt_s,
            wind: c.wind.take(),
            center: c.center.take(),
        };
        let sent = c
            .worker
            .as_ref()
            .and_then(|w| w.jobs.as_ref())
            .map(|q| q.send(job));
        match sent {
            Some(Ok(())) => {
                c.in_flight = true;
                Ok(())
            }
            // The worker is gone (it cannot be, but the truth must come back).
            Some(Err(std::sync::mpsc::SendError(job))) => {
                let shown = std::mem::replace(&mut *self.write(), job.truth);
                c.spare.push(shown);
                c.spare.extend(job.view);
                c.worker = None;
                Err(Error::new(
                    ErrorKind::Internal,
                    "internal error (a bug in windsph): the worker thread is gone",
                ))
            }
            None => unreachable!("the worker was started above"),
        }
    }

    /// Publishes the work in flight once it has finished (with `block`,
    /// waiting for it): returns whether there was finished work to publish,
    /// or that work's error (`Budget`, `Unstable`, as [`Domain::step`]
    /// reports them; the state is published all the same).
    pub fn fetch_results(&self, block: bool) -> Result<bool> {
        let mut c = self.control();
        match self.finish(&mut c, block) {
            None => Ok(false),
            Some(r) => r.map(|()| true),
        }
    }

    /// Takes the finished work back, if any (waiting for it with `block`),
    /// and puts the truth in front; returns the work's result.
    fn finish(&self, c: &mut Control, block: bool) -> Option<Result<()>> {
        if !c.in_flight {
            return None;
        }
        let worker = c.worker.as_ref().expect("work in flight has a worker");
        let done = if block {
            worker.done.recv().ok()
        } else {
            match worker.done.try_recv() {
                Ok(d) => Some(d),
                Err(TryRecvError::Empty) => return None,
                Err(TryRecvError::Disconnected) => None,
            }
        };
        c.in_flight = false;
        let Some(done) = done else {
            // The worker died with the truth: nothing can be recovered.
            c.worker = None;
            return Some(Err(Error::new(
                ErrorKind::Internal,
                "internal error (a bug in windsph): the worker thread ended with work in flight",
            )));
        };
        let shown = std::mem::replace(&mut *self.write(), done.truth);
        c.spare.push(shown);
        if done.published {
            c.fresh = done.view;
        } else {
            return Some(Err(Error::new(
                ErrorKind::Internal,
                "internal error (a bug in windsph): publishing the background work panicked",
            )));
        }
        Some(done.result)
    }

    /// The truth, changed by `f` after any work in flight has finished and
    /// been published (that work's result is returned by `finish`'s caller).
    fn change<R>(&self, c: &mut Control, f: impl FnOnce(&mut Domain) -> R) -> R {
        if let Some(v) = c.fresh.take() {
            c.spare.push(v);
        }
        f(&mut self.write())
    }

    /// Runs `f` on the domain itself once any work in flight has finished
    /// (its result is dropped: the change starts the state anew, as a load
    /// does). Readers see the change when `f` returns.
    pub fn with_domain<R>(&self, f: impl FnOnce(&mut Domain) -> R) -> R {
        let mut c = self.control();
        let _ = self.finish(&mut c, true);
        self.change(&mut c, f)
    }

    /// Advances `dt_s` on the caller's thread, as [`Domain::step`]: with work
    /// in flight, waits for it and publishes it first, and returns its
    /// error if it failed (then nothing more is stepped).
    pub fn step(&self, dt_s: f64) -> Result<()> {
        let mut c = self.control();
        if let Some(Err(e)) = self.finish(&mut c, true) {
            return Err(e);
        }
        self.change(&mut c, |d| d.step(dt_s))
    }

    /// [`Domain::set_global_wind`]: at once while idle; while work is in
    /// flight, checked now and recorded for the next `simulate`.
    pub fn set_global_wind(&self, wind: Vec3) -> Result<()> {
        check_wind(wind)?;
        let mut c = self.control();
        if c.in_flight {
            c.wind = Some(wind);
            return Ok(());
        }
        self.change(&mut c, |d| d.set_global_wind(wind))
    }

    /// [`Domain::set_center`]: at once while idle; while work is in flight,
    /// checked now and recorded for the next `simulate`. A short move (less
    /// than half a spacing) leaves the centre to the next substep, so the
    /// published view still reads as the truth and the next `simulate`
    /// copies nothing.
    pub fn set_center(&self, x: f64, y: f64) -> Result<()> {
        check_center(x, y)?;
        let mut c = self.control();
        if c.in_flight {
            self.read().terrain().ok_or_else(no_terrain)?;
            c.center = Some(DVec2::new(x, y));
            return Ok(());
        }
        let mut front = self.write();
        let before = front.center();
        front.set_center(x, y)?;
        if front.center() != before {
            if let Some(v) = c.fresh.take() {
                c.spare.push(v);
            }
        }
        Ok(())
    }

    /// Heap memory of the particle sets of the domain and of its views,
    /// bytes; `None` while work is in flight (the worker holds the domain).
    pub fn particle_heap_bytes(&self) -> Option<usize> {
        let c = self.control();
        if c.in_flight {
            return None;
        }
        let views: usize = c
            .fresh
            .iter()
            .chain(c.spare.iter())
            .map(|v| v.particle_heap_bytes())
            .sum();
        Some(views + self.read().particle_heap_bytes())
    }
}

impl Drop for Background {
    fn drop(&mut self) {
        // The worker holds the truth while in flight: wait for it, so the
        // worker's thread is joined with nothing of the domain left behind.
        let c = self.control.get_mut().unwrap_or_else(|e| e.into_inner());
        if c.in_flight {
            if let Some(w) = &c.worker {
                let _ = w.done.recv();
            }
            c.in_flight = false;
        }
        c.worker = None;
    }
}

fn start_worker() -> Result<Worker> {
    let (jobs, queue) = sync_channel::<Job>(1);
    let (done_tx, done) = sync_channel::<Done>(1);
    let thread = std::thread::Builder::new()
        .name("windsph-worker".into())
        .spawn(move || work(queue, done_tx))
        .map_err(|e| Error::new(ErrorKind::OutOfMemory, format!("worker thread: {e}")))?;
    Ok(Worker {
        jobs: Some(jobs),
        done,
        thread: Some(thread),
    })
}
