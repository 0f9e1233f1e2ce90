// SPDX-License-Identifier: GPL-2.0
/*
 * headingd_gpio_mock: a GPIO chip with no hardware behind it, for headingd's qemu test.
 *
 * Why this exists: Debian's amd64 kernels (6.1 and 6.12 in bookworm) are built without
 * CONFIG_GPIO_MOCKUP, CONFIG_GPIO_SIM and CONFIG_GPIO_VIRTIO, and qemu's pc machine has no
 * GPIO controller that kernel drives. This module is built at test time against Debian's
 * own linux-headers package (tests/vm/build-gpio-mock.sh) and loaded into Debian's own
 * kernel, so the daemon's libgpiod code runs against the real gpiolib character device
 * (v1 line-event uAPI for libgpiod 1.6, v2 for 2.x), edge detection and active-low handling
 * included. Only the pin itself is simulated. It is GPL-2.0 (kernel modules must be to use
 * gpiolib's irqchip helpers); it is a test fixture and is not part of headingd.
 *
 * Interface (debugfs, like gpio-mockup's): /sys/kernel/debug/headingd-gpio-mock/<offset>;
 * write '0' or '1' to set the physical level of input line <offset>, read it back.
 * A write that changes the level and matches the trigger the consumer asked for (rising,
 * falling or both; physical levels, so gpiolib's active-low inversion is exercised) raises
 * the line's interrupt synchronously in the writer's context: the chip is a sleeping chip
 * with nested threaded interrupts, so the edge is queued by gpiolib before write() returns.
 *
 * Parameters: lines (default 8), named "hdg-mock-<offset>" so lookups by name work too.
 */
#include <linux/debugfs.h>
#include <linux/gpio/driver.h>
#include <linux/irq.h>
#include <linux/kernel.h>
#include <linux/kstrtox.h>
#include <linux/module.h>
#include <linux/mutex.h>
#include <linux/slab.h>
#include <linux/uaccess.h>

#define MOCK_LINES_MAX 32

static unsigned int lines = 8;
module_param(lines, uint, 0444);
MODULE_PARM_DESC(lines, "number of GPIO lines (1..32, default 8)");

struct mock_line {
	struct mock_chip *chip;
	unsigned int offset;
	bool level;             /* physical level */
	bool irq_enabled;
	unsigned int trigger;   /* IRQ_TYPE_EDGE_* as set by the consumer */
	char name[24];
};

struct mock_chip {
	struct gpio_chip gc;
	struct mutex lock;      /* levels and irq state: writers vs gpiolib callbacks */
	struct dentry *dir;
	struct mock_line line[MOCK_LINES_MAX];
	const char *names[MOCK_LINES_MAX];
};

static struct mock_chip *mock;

static int mock_get(struct gpio_chip *gc, unsigned int offset)
{
	struct mock_chip *m = gpiochip_get_data(gc);
	int v;

	mutex_lock(&m->lock);
	v = m->line[offset].level;
	mutex_unlock(&m->lock);
	return v;
}

static int mock_get_direction(struct gpio_chip *gc, unsigned int offset)
{
	return GPIO_LINE_DIRECTION_IN;
}

static int mock_direction_input(struct gpio_chip *gc, unsigned int offset)
{
	return 0;
}

/* Input-only pins: a consumer asking to drive one is told no. */
static int mock_direction_output(struct gpio_chip *gc, unsigned int offset, int value)
{
	return -EPERM;
}

static void mock_irq_mask(struct irq_data *d)
{
	struct gpio_chip *gc = irq_data_get_irq_chip_data(d);
	struct mock_chip *m = gpiochip_get_data(gc);
	irq_hw_number_t hw = irqd_to_hwirq(d);

	m->line[hw].irq_enabled = false;
	gpiochip_disable_irq(gc, hw);
}

static void mock_irq_unmask(struct irq_data *d)
{
	struct gpio_chip *gc = irq_data_get_irq_chip_data(d);
	struct mock_chip *m = gpiochip_get_data(gc);
	irq_hw_number_t hw = irqd_to_hwirq(d);

	gpiochip_enable_irq(gc, hw);
	m->line[hw].irq_enabled = true;
}

static int mock_irq_set_type(struct irq_data *d, unsigned int type)
{
	struct gpio_chip *gc = irq_data_get_irq_chip_data(d);
	struct mock_chip *m = gpiochip_get_data(gc);

	/* Edges only: a level interrupt would need re-raising while the level holds. */
	if (type & ~IRQ_TYPE_EDGE_BOTH)
		return -EINVAL;
	m->line[irqd_to_hwirq(d)].trigger = type;
	return 0;
}

static const struct irq_chip mock_irq_chip = {
	.name = "headingd-gpio-mock",
	.irq_mask = mock_irq_mask,
	.irq_unmask = mock_irq_unmask,
	.irq_set_type = mock_irq_set_type,
	.flags = IRQCHIP_IMMUTABLE | IRQCHIP_SKIP_SET_WAKE,
	GPIOCHIP_IRQ_RESOURCE_HELPERS,
};

/* Set the physical level; raise the interrupt when the edge is one the consumer wants. */
static void mock_line_set(struct mock_line *l, bool level)
{
	struct mock_chip *m = l->chip;
	bool fire = false;
	unsigned int irq;

	mutex_lock(&m->lock);
	if (l->level != level) {
		unsigned int edge = level ? IRQ_TYPE_EDGE_RISING : IRQ_TYPE_EDGE_FALLING;

		l->level = level;
		fire = l->irq_enabled && (l->trigger & edge);
	}
	mutex_unlock(&m->lock);
	/* Outside the lock: gpiolib's both-edges thread reads the value back (mock_get). */
	if (fire) {
		irq = irq_find_mapping(m->gc.irq.domain, l->offset);
		if (irq)
			handle_nested_irq(irq);
	}
}

static ssize_t mock_line_write(struct file *file, const char __user *ubuf, size_t len, loff_t *ppos)
{
	struct mock_line *l = file->private_data;
	bool level;
	int rc;

	rc = kstrtobool_from_user(ubuf, len, &level);
	if (rc)
		return rc;
	mock_line_set(l, level);
	return len;
}

static ssize_t mock_line_read(struct file *file, char __user *ubuf, size_t len, loff_t *ppos)
{
	struct mock_line *l = file->private_data;
	char buf[3];

	mutex_lock(&l->chip->lock);
	buf[0] = l->level ? '1' : '0';
	mutex_unlock(&l->chip->lock);
	buf[1] = '\n';
	buf[2] = '\0';
	return simple_read_from_buffer(ubuf, len, ppos, buf, 2);
}

static const struct file_operations mock_line_fops = {
	.owner = THIS_MODULE,
	.open = simple_open,
	.read = mock_line_read,
	.write = mock_line_write,
	.llseek = default_llseek,
};

static int __init mock_init(void)
{
	struct gpio_irq_chip *girq;
	unsigned int i;
	int rc;

	if (lines < 1 || lines > MOCK_LINES_MAX)
		return -EINVAL;
	mock = kzalloc(sizeof(*mock), GFP_KERNEL);
	if (!mock)
		return -ENOMEM;
	mutex_init(&mock->lock);
	for (i = 0; i < lines; i++) {
		mock->line[i].chip = mock;
		mock->line[i].offset = i;
		snprintf(mock->line[i].name, sizeof(mock->line[i].name), "hdg-mock-%u", i);
		mock->names[i] = mock->line[i].name;
	}

	mock->gc.label = "headingd-gpio-mock";
	mock->gc.owner = THIS_MODULE;
	mock->gc.base = -1;
	mock->gc.ngpio = lines;
	mock->gc.names = mock->names;
	mock->gc.can_sleep = true;
	mock->gc.get = mock_get;
	mock->gc.get_direction = mock_get_direction;
	mock->gc.direction_input = mock_direction_input;
	mock->gc.direction_output = mock_direction_output;

	girq = &mock->gc.irq;
	gpio_irq_chip_set_chip(girq, &mock_irq_chip);
	girq->handler = handle_simple_irq;
	girq->default_type = IRQ_TYPE_NONE;
	girq->threaded = true;  /* nested: edges are raised from process context */

	rc = gpiochip_add_data(&mock->gc, mock);
	if (rc) {
		kfree(mock);
		return rc;
	}

	mock->dir = debugfs_create_dir("headingd-gpio-mock", NULL);
	for (i = 0; i < lines; i++) {
		char fname[12];

		snprintf(fname, sizeof(fname), "%u", i);
		debugfs_create_file(fname, 0600, mock->dir, &mock->line[i], &mock_line_fops);
	}
	pr_info("headingd-gpio-mock: %u lines, first GPIO number %d\n", lines, mock->gc.base);
	return 0;
}

static void __exit mock_exit(void)
{
	debugfs_remove_recursive(mock->dir);
	gpiochip_remove(&mock->gc);
	kfree(mock);
}

module_init(mock_init);
module_exit(mock_exit);
MODULE_DESCRIPTION("GPIO chip with debugfs-driven inputs and edge interrupts, for headingd's qemu test");
MODULE_LICENSE("GPL");
