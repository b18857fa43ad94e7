//! Command pools, buffers and fences: record, submit, wait.

use std::sync::Arc;
use std::time::Duration;

use ash::vk;

use super::device::Device;
use crate::error::{Error, Result, VkContext};

/// Long enough for a 16384² frame on a CPU device, short enough that a hang is reported.
pub const FENCE_TIMEOUT: Duration = Duration::from_secs(300);

/// One reusable command buffer with its own pool and fence. Each `run` records, submits and
/// waits, so resources used by the recording may be dropped once it returns; `submit` and
/// `finish` split it, for frames in flight (one `Commands` per frame slot).
///
/// When a wait times out the submission is still pending: the command buffer may not be
/// reset and nothing it uses may be destroyed. `run` then refuses work until `wait_idle`
/// has waited it out, `run_settled` waits it out itself (for recordings that use resources
/// the caller drops on return), and `Drop` waits before destroying anything.
pub struct Commands {
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    device: Arc<Device>,
    timeout: Duration,
    /// A submission not waited for yet: submitted without waiting, or whose wait timed out.
    in_flight: bool,
    name: String,
}

impl Commands {
    pub fn new(device: &Arc<Device>, name: &str) -> Result<Commands> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create infos on a live device; each handle is owned by `this` at once.
        let pool = unsafe { device.raw.create_command_pool(&info, None) }.vk("vkCreateCommandPool")?;
        let mut this = Commands {
            pool,
            cmd: vk::CommandBuffer::null(),
            fence: vk::Fence::null(),
            device: device.clone(),
            timeout: FENCE_TIMEOUT,
            in_flight: false,
            name: name.into(),
        };
        let alloc =
            vk::CommandBufferAllocateInfo::default().command_pool(pool).level(vk::CommandBufferLevel::PRIMARY).command_buffer_count(1);
        this.cmd = unsafe { device.raw.allocate_command_buffers(&alloc) }.vk("vkAllocateCommandBuffers")?[0];
        this.fence = unsafe { device.raw.create_fence(&vk::FenceCreateInfo::default(), None) }.vk("vkCreateFence")?;
        device.set_name(pool, &format!("{name} pool"));
        device.set_name(this.cmd, name);
        device.set_name(this.fence, &format!("{name} fence"));
        Ok(this)
    }

    /// How long `run` waits for the GPU before it reports a timeout (default 300 s).
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.timeout = timeout;
    }

    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    /// Waits, without a time limit, for a submission that timed out; then `run` works again.
    pub fn wait_idle(&mut self) -> Result<()> {
        if !self.in_flight {
            return Ok(());
        }
        let dev = &self.device.raw;
        // SAFETY: the fence belongs to the pending submission.
        unsafe { dev.wait_for_fences(&[self.fence], true, u64::MAX) }.vk("vkWaitForFences (waiting out a timed-out submission)")?;
        // SAFETY: the fence is signalled and no longer in use.
        unsafe { dev.reset_fences(&[self.fence]) }.vk("vkResetFences")?;
        self.in_flight = false;
        Ok(())
    }

    /// Like `run`, but a timed-out submission is waited out before returning the error, so
    /// resources the recording used may be dropped by the caller (staging buffers, readbacks).
    pub fn run_settled<T>(&mut self, record: impl FnOnce(&ash::Device, vk::CommandBuffer) -> Result<T>) -> Result<T> {
        let result = self.run(record);
        if result.is_err() && self.in_flight {
            self.wait_idle()?;
        }
        result
    }

    /// Records with `record`, submits to the queue and waits for completion.
    pub fn run<T>(&mut self, record: impl FnOnce(&ash::Device, vk::CommandBuffer) -> Result<T>) -> Result<T> {
        let value = self.submit(record)?;
        self.finish()?;
        Ok(value)
    }

    /// Records with `record` and submits, without waiting: `finish` waits. Until then the
    /// command buffer and what it uses stay in use, and `submit` and `run` refuse work.
    pub fn submit<T>(&mut self, record: impl FnOnce(&ash::Device, vk::CommandBuffer) -> Result<T>) -> Result<T> {
        if self.in_flight {
            return Err(Error::GpuBusy { what: self.name.clone() });
        }
        let dev = &self.device.raw;
        let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: no submission of this buffer is pending (`in_flight` is false).
        unsafe {
            dev.reset_command_buffer(self.cmd, vk::CommandBufferResetFlags::empty()).vk("vkResetCommandBuffer")?;
            dev.begin_command_buffer(self.cmd, &begin).vk("vkBeginCommandBuffer")?;
        }
        let recorded = record(dev, self.cmd);
        // SAFETY: the buffer is recording; it is ended even when recording failed.
        let ended = unsafe { dev.end_command_buffer(self.cmd) }.vk("vkEndCommandBuffer");
        let value = recorded?;
        ended?;
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(self.cmd)];
        let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cmds)];
        {
            let queue = self.device.queue();
            // SAFETY: the command buffer is executable and the fence unsignalled.
            unsafe { dev.queue_submit2(*queue, &submit, self.fence) }.vk("vkQueueSubmit2")?;
        }
        self.in_flight = true;
        Ok(value)
    }

    /// Whether a submission has not been waited for yet.
    pub fn pending(&self) -> bool {
        self.in_flight
    }

    /// Waits for the pending submission, if any, up to the timeout. After a timeout it is
    /// still pending: `wait_idle` waits it out.
    pub fn finish(&mut self) -> Result<()> {
        if !self.in_flight {
            return Ok(());
        }
        let dev = &self.device.raw;
        let nanos = u64::try_from(self.timeout.as_nanos()).unwrap_or(u64::MAX);
        // SAFETY: the fence belongs to the pending submission.
        match unsafe { dev.wait_for_fences(&[self.fence], true, nanos) } {
            Ok(()) => {}
            Err(vk::Result::TIMEOUT) => {
                return Err(Error::GpuTimeout { what: self.name.clone(), seconds: self.timeout.as_secs_f64() });
            }
            Err(result) => return Err(Error::Vulkan { what: "vkWaitForFences", result }),
        }
        // SAFETY: the fence is signalled and no longer in use.
        unsafe { dev.reset_fences(&[self.fence]) }.vk("vkResetFences")?;
        self.in_flight = false;
        Ok(())
    }
}

impl Drop for Commands {
    fn drop(&mut self) {
        if self.in_flight {
            // Never destroy what a pending submission uses: wait it out (a lost device
            // returns at once with an error, which leaves nothing to wait for).
            let _ = self.wait_idle();
        }
        // SAFETY: `run` waited for each submission and a timed-out one was waited out above,
        // so nothing is pending on these objects.
        unsafe {
            if self.fence != vk::Fence::null() {
                self.device.raw.destroy_fence(self.fence, None);
            }
            // Destroying the pool frees its command buffers.
            self.device.raw.destroy_command_pool(self.pool, None);
        }
    }
}
